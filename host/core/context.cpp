#include "host/core/context.h"

namespace facexfer::vk {

Result<Context> Context::create(const std::string& wanted, const InstanceOptions& options) {
  Context c;
  FX_ASSIGN_OR_RETURN(Instance instance, Instance::create(options));
  c.instance = std::make_unique<Instance>(std::move(instance));
  FX_ASSIGN_OR_RETURN(Device device, Device::create(*c.instance, DeviceOptions{wanted}));
  c.device = std::make_unique<Device>(std::move(device));
  return c;
}

}  // namespace facexfer::vk
