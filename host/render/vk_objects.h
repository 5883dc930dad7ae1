// Small owners for the Vulkan objects the renderer needs beyond host/core's compute set: one
// class per handle, made by a factory returning Result, freed in the destructor, move-only
// (the uVkCompute pattern of host/core). Graphics-only, so they live here rather than in core;
// none may outlive the vk::Device it was made on.
#pragma once

#include <vulkan/vulkan.h>

#include <utility>

#include "host/core/device.h"
#include "host/core/status.h"

namespace facexfer::render {

// Owns one VkXxx handle of a VkDevice, destroyed with the matching vkDestroyXxx.
template <typename Handle, void (*Destroy)(VkDevice, Handle, const VkAllocationCallbacks*)>
class DeviceHandle {
 public:
  DeviceHandle() = default;
  DeviceHandle(VkDevice device, Handle handle) : device_(device), handle_(handle) {}
  DeviceHandle(DeviceHandle&& o) noexcept
      : device_(std::exchange(o.device_, VK_NULL_HANDLE)), handle_(std::exchange(o.handle_, VK_NULL_HANDLE)) {}
  DeviceHandle& operator=(DeviceHandle&& o) noexcept {
    if (this != &o) {
      reset();
      device_ = std::exchange(o.device_, VK_NULL_HANDLE);
      handle_ = std::exchange(o.handle_, VK_NULL_HANDLE);
    }
    return *this;
  }
  DeviceHandle(const DeviceHandle&) = delete;
  DeviceHandle& operator=(const DeviceHandle&) = delete;
  ~DeviceHandle() { reset(); }

  Handle get() const { return handle_; }
  void reset() {
    if (handle_ != VK_NULL_HANDLE) Destroy(device_, handle_, nullptr);
    handle_ = VK_NULL_HANDLE;
  }

 private:
  VkDevice device_ = VK_NULL_HANDLE;
  Handle handle_ = VK_NULL_HANDLE;
};

using ShaderModule = DeviceHandle<VkShaderModule, vkDestroyShaderModule>;
using RenderPass = DeviceHandle<VkRenderPass, vkDestroyRenderPass>;
using Framebuffer = DeviceHandle<VkFramebuffer, vkDestroyFramebuffer>;
using PipelineLayout = DeviceHandle<VkPipelineLayout, vkDestroyPipelineLayout>;
using Pipeline = DeviceHandle<VkPipeline, vkDestroyPipeline>;
using DescriptorSetLayout = DeviceHandle<VkDescriptorSetLayout, vkDestroyDescriptorSetLayout>;
using DescriptorPool = DeviceHandle<VkDescriptorPool, vkDestroyDescriptorPool>;
using Sampler = DeviceHandle<VkSampler, vkDestroySampler>;
using ImageView = DeviceHandle<VkImageView, vkDestroyImageView>;
using DeviceMemory = DeviceHandle<VkDeviceMemory, vkFreeMemory>;
using VkImageHandle = DeviceHandle<VkImage, vkDestroyImage>;
using VkBufferHandle = DeviceHandle<VkBuffer, vkDestroyBuffer>;

// A 2D image with its memory and one view (single mip level and layer).
class Image {
 public:
  static Result<Image> create(const vk::Device& device, VkFormat format, uint32_t width, uint32_t height,
                              VkImageUsageFlags usage, VkImageAspectFlags aspect);
  VkImage handle() const { return image_.get(); }
  VkImageView view() const { return view_.get(); }
  VkFormat format() const { return format_; }
  uint32_t width() const { return width_; }
  uint32_t height() const { return height_; }

 private:
  // Declared in this order so that the view goes first, then the image, then its memory.
  DeviceMemory memory_;
  VkImageHandle image_;
  ImageView view_;
  VkFormat format_ = VK_FORMAT_UNDEFINED;
  uint32_t width_ = 0, height_ = 0;
};

// A buffer in host-visible, host-coherent memory, mapped for its whole life: vertex data and
// read-back targets (the renderer's data is small, so no staging copy is worth it).
class HostBuffer {
 public:
  static Result<HostBuffer> create(const vk::Device& device, VkDeviceSize bytes, VkBufferUsageFlags usage);
  HostBuffer() = default;
  HostBuffer(HostBuffer&& o) noexcept { *this = std::move(o); }
  HostBuffer& operator=(HostBuffer&& o) noexcept {
    if (this != &o) {
      unmap();
      memory_ = std::move(o.memory_);
      buffer_ = std::move(o.buffer_);
      device_ = std::exchange(o.device_, VK_NULL_HANDLE);
      mapped_ = std::exchange(o.mapped_, nullptr);
      size_ = std::exchange(o.size_, 0);
    }
    return *this;
  }
  HostBuffer(const HostBuffer&) = delete;
  HostBuffer& operator=(const HostBuffer&) = delete;
  ~HostBuffer() { unmap(); }

  VkBuffer handle() const { return buffer_.get(); }
  void* mapped() const { return mapped_; }
  VkDeviceSize size() const { return size_; }

 private:
  void unmap() {
    if (mapped_) vkUnmapMemory(device_, memory_.get());
    mapped_ = nullptr;
  }
  DeviceMemory memory_;
  VkBufferHandle buffer_;  // destroyed before its memory (members go in reverse order)
  VkDevice device_ = VK_NULL_HANDLE;
  void* mapped_ = nullptr;
  VkDeviceSize size_ = 0;
};

// A memory type of the device's physical device with all of `want`, allowed by `bits`.
Result<uint32_t> find_memory_type(const vk::Device& device, uint32_t bits, VkMemoryPropertyFlags want);

}  // namespace facexfer::render
