// The Vulkan instance (headless: no surface extensions) and what it can see.
#pragma once

#include <vulkan/vulkan.h>

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "host/core/status.h"

namespace facexfer::vk {

struct InstanceOptions {
  // Enables VK_LAYER_KHRONOS_validation and a debug messenger. Default: on when the environment
  // variable FACEXFER_VALIDATION=1 (the test suite sets it), off otherwise.
  bool validation = false;
  // Called for every validation warning or error (after counting it). Default: print to stderr.
  std::function<void(const std::string&)> on_message;
};
InstanceOptions default_instance_options();

// What a device offers, read once so that selection can be tested without a GPU.
struct PhysicalDeviceInfo {
  uint32_t index = 0;  // position in vkEnumeratePhysicalDevices
  std::string name;
  VkPhysicalDeviceType type = VK_PHYSICAL_DEVICE_TYPE_OTHER;
  uint32_t api_version = 0;
  std::string driver;  // driver name and info, e.g. "llvmpipe" / "NVIDIA 550.54"
  int32_t compute_queue_family = -1;  // -1: none with compute
  uint32_t timestamp_valid_bits = 0;  // of that queue family; 0: no timestamps
  float timestamp_period_ns = 0;
  uint32_t subgroup_size = 0;
  uint32_t max_workgroup_invocations = 0;
  uint32_t max_workgroup_count_x = 0;
  uint32_t max_push_constants_size = 0;
  uint32_t max_storage_buffer_range = 0;
  uint64_t device_local_bytes = 0;  // largest DEVICE_LOCAL heap
};

const char* device_type_name(VkPhysicalDeviceType type);

class Instance {
 public:
  static Result<Instance> create(const InstanceOptions& options = default_instance_options());
  Instance(Instance&&) noexcept;
  Instance& operator=(Instance&&) noexcept;
  Instance(const Instance&) = delete;
  Instance& operator=(const Instance&) = delete;
  ~Instance();

  VkInstance handle() const { return instance_; }
  const std::vector<PhysicalDeviceInfo>& devices() const { return devices_; }
  VkPhysicalDevice physical_device(uint32_t index) const { return physical_[index]; }
  bool validation_enabled() const { return messenger_ != VK_NULL_HANDLE; }
  // Validation warnings and errors seen so far (tests assert this stays 0).
  int validation_message_count() const { return state_ ? state_->count.load() : 0; }

  struct MessengerState {
    std::atomic<int> count{0};
    std::function<void(const std::string&)> on_message;
  };

 private:
  Instance() = default;
  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  std::unique_ptr<MessengerState> state_;  // stable address for the callback across moves
  std::vector<VkPhysicalDevice> physical_;
  std::vector<PhysicalDeviceInfo> devices_;
};

// How the user picks a device: "" picks automatically (a discrete GPU, then an integrated one,
// then a virtual one, then a CPU driver such as lavapipe); a number picks that index; any other
// text picks the first device whose name contains it (case-insensitive).
struct DeviceChoice {
  uint32_t index = 0;
  std::vector<std::string> rejected;  // "name: why" for each device passed over
};
Result<DeviceChoice> choose_device(const std::vector<PhysicalDeviceInfo>& devices, const std::string& wanted);

}  // namespace facexfer::vk
