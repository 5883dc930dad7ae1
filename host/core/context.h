// An instance and the device chosen on it, kept together so the device never outlives (or sees
// a moved) instance. Not a god object: it creates nothing else; kernels take the Device.
#pragma once

#include <memory>

#include "host/core/device.h"
#include "host/core/instance.h"

namespace facexfer::vk {

struct Context {
  std::unique_ptr<Instance> instance;
  std::unique_ptr<Device> device;

  // `wanted`: see choose_device ("" = automatic).
  static Result<Context> create(const std::string& wanted = "",
                                const InstanceOptions& options = default_instance_options());
};

}  // namespace facexfer::vk
