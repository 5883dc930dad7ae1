// A logical device with one compute queue, and the buffers it owns. Each class owns exactly one
// Vulkan object (uVkCompute): made by a factory returning Result, freed in its destructor,
// move-only. A Buffer must not outlive its Device.
#pragma once

#include <vulkan/vulkan.h>

#include <cstring>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "host/core/instance.h"
#include "host/core/status.h"

namespace facexfer::vk {

class Device;

// A storage buffer. Memory is device-local; where the driver also makes that memory
// host-visible (lavapipe, integrated GPUs, resizable BAR) it is mapped and written directly,
// otherwise uploads and downloads go through a staging buffer (Device::upload/download).
class Buffer {
 public:
  Buffer() = default;
  Buffer(Buffer&&) noexcept;
  Buffer& operator=(Buffer&&) noexcept;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  ~Buffer();

  VkBuffer handle() const { return buffer_; }
  VkDeviceSize size() const { return size_; }
  void* mapped() const { return mapped_; }  // nullptr unless host-visible

 private:
  friend class Device;
  VkDevice device_ = VK_NULL_HANDLE;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkDeviceSize size_ = 0;
  void* mapped_ = nullptr;
};

struct DeviceOptions {
  std::string wanted;  // see choose_device
};

class Device {
 public:
  static Result<Device> create(const Instance& instance, const DeviceOptions& options = {});
  Device(Device&&) noexcept;
  Device& operator=(Device&&) noexcept;
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;
  ~Device();

  VkDevice handle() const { return device_; }
  VkQueue queue() const { return queue_; }
  uint32_t queue_family() const { return queue_family_; }
  const PhysicalDeviceInfo& info() const { return info_; }
  const Instance& instance() const { return *instance_; }

  // A storage buffer of `bytes` (rounded up to 4; a zero size gets 4 so that empty inputs bind).
  Result<Buffer> create_buffer(VkDeviceSize bytes, bool host_visible_required = false) const;
  // Copies host bytes into / out of a buffer (blocking). `bytes` <= buffer size.
  Status upload(Buffer& dst, const void* src, size_t bytes) const;
  Status download(const Buffer& src, void* dst, size_t bytes) const;

  template <typename T>
  Result<Buffer> create_buffer_from(std::span<const T> data) const {
    FX_ASSIGN_OR_RETURN(Buffer b, create_buffer(data.size_bytes()));
    FX_RETURN_IF_ERROR(upload(b, data.data(), data.size_bytes()));
    return b;
  }
  template <typename T>
  Status read_into(const Buffer& src, std::span<T> out) const {
    return download(src, out.data(), out.size_bytes());
  }

  // Runs `record` on a one-time command buffer, submits it and waits for the fence.
  Status run_commands(const std::function<void(VkCommandBuffer)>& record) const;

 private:
  Device() = default;
  Result<uint32_t> memory_type(uint32_t bits, VkMemoryPropertyFlags want) const;
  Result<Buffer> make_buffer(VkDeviceSize bytes, VkBufferUsageFlags usage, VkMemoryPropertyFlags want,
                             VkMemoryPropertyFlags fallback) const;

  const Instance* instance_ = nullptr;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  uint32_t queue_family_ = 0;
  VkCommandPool pool_ = VK_NULL_HANDLE;  // for run_commands
  VkPhysicalDeviceMemoryProperties memory_{};
  PhysicalDeviceInfo info_;
};

}  // namespace facexfer::vk
