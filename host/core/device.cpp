#include "host/core/device.h"

#include <utility>

#include "host/core/vk_error.h"

namespace facexfer::vk {

// ---------------------------------------------------------------------------------------- Buffer
Buffer::Buffer(Buffer&& o) noexcept { *this = std::move(o); }

Buffer& Buffer::operator=(Buffer&& o) noexcept {
  if (this != &o) {
    this->~Buffer();
    device_ = std::exchange(o.device_, VK_NULL_HANDLE);
    buffer_ = std::exchange(o.buffer_, VK_NULL_HANDLE);
    memory_ = std::exchange(o.memory_, VK_NULL_HANDLE);
    size_ = std::exchange(o.size_, 0);
    mapped_ = std::exchange(o.mapped_, nullptr);
  }
  return *this;
}

Buffer::~Buffer() {
  if (device_ == VK_NULL_HANDLE) return;
  if (mapped_) vkUnmapMemory(device_, memory_);
  if (buffer_) vkDestroyBuffer(device_, buffer_, nullptr);
  if (memory_) vkFreeMemory(device_, memory_, nullptr);
  device_ = VK_NULL_HANDLE;
  buffer_ = VK_NULL_HANDLE;
  memory_ = VK_NULL_HANDLE;
  mapped_ = nullptr;
}

// ---------------------------------------------------------------------------------------- Device
Result<Device> Device::create(const Instance& instance, const DeviceOptions& options) {
  FX_ASSIGN_OR_RETURN(DeviceChoice choice, choose_device(instance.devices(), options.wanted));
  Device d;
  d.instance_ = &instance;
  d.info_ = instance.devices()[choice.index];
  d.physical_ = instance.physical_device(choice.index);
  d.queue_family_ = static_cast<uint32_t>(d.info_.compute_queue_family);
  vkGetPhysicalDeviceMemoryProperties(d.physical_, &d.memory_);

  float priority = 1.0f;
  VkDeviceQueueCreateInfo q{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  q.queueFamilyIndex = d.queue_family_;
  q.queueCount = 1;
  q.pQueuePriorities = &priority;
  VkDeviceCreateInfo ci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
  ci.queueCreateInfoCount = 1;
  ci.pQueueCreateInfos = &q;
  VK_RETURN_IF_ERROR(vkCreateDevice(d.physical_, &ci, nullptr, &d.device_));
  vkGetDeviceQueue(d.device_, d.queue_family_, 0, &d.queue_);

  VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pci.flags = VK_COMMAND_POOL_CREATE_TRANSIENT_BIT | VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pci.queueFamilyIndex = d.queue_family_;
  VK_RETURN_IF_ERROR(vkCreateCommandPool(d.device_, &pci, nullptr, &d.pool_));
  return d;
}

Device::Device(Device&& o) noexcept { *this = std::move(o); }

Device& Device::operator=(Device&& o) noexcept {
  if (this != &o) {
    this->~Device();
    instance_ = o.instance_;
    physical_ = o.physical_;
    device_ = std::exchange(o.device_, VK_NULL_HANDLE);
    queue_ = o.queue_;
    queue_family_ = o.queue_family_;
    pool_ = std::exchange(o.pool_, VK_NULL_HANDLE);
    memory_ = o.memory_;
    info_ = std::move(o.info_);
  }
  return *this;
}

Device::~Device() {
  if (device_ == VK_NULL_HANDLE) return;
  vkDeviceWaitIdle(device_);
  if (pool_) vkDestroyCommandPool(device_, pool_, nullptr);
  vkDestroyDevice(device_, nullptr);
  device_ = VK_NULL_HANDLE;
  pool_ = VK_NULL_HANDLE;
}

Result<uint32_t> Device::memory_type(uint32_t bits, VkMemoryPropertyFlags want) const {
  for (uint32_t i = 0; i < memory_.memoryTypeCount; ++i)
    if ((bits & (1u << i)) && (memory_.memoryTypes[i].propertyFlags & want) == want) return i;
  return error("no memory type with the wanted properties");
}

Result<Buffer> Device::make_buffer(VkDeviceSize bytes, VkBufferUsageFlags usage, VkMemoryPropertyFlags want,
                                   VkMemoryPropertyFlags fallback) const {
  Buffer b;
  b.device_ = device_;
  b.size_ = std::max<VkDeviceSize>(4, (bytes + 3) & ~VkDeviceSize(3));
  VkBufferCreateInfo ci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  ci.size = b.size_;
  ci.usage = usage;
  ci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  VK_RETURN_IF_ERROR(vkCreateBuffer(device_, &ci, nullptr, &b.buffer_));
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(device_, b.buffer_, &req);
  auto type = memory_type(req.memoryTypeBits, want);
  if (!type.ok()) type = memory_type(req.memoryTypeBits, fallback);
  if (!type.ok()) return type.status().with_context("allocating a buffer of " + std::to_string(bytes) + " bytes");
  VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  ai.allocationSize = req.size;
  ai.memoryTypeIndex = *type;
  VK_RETURN_IF_ERROR(vkAllocateMemory(device_, &ai, nullptr, &b.memory_));
  VK_RETURN_IF_ERROR(vkBindBufferMemory(device_, b.buffer_, b.memory_, 0));
  if (memory_.memoryTypes[*type].propertyFlags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT &&
      memory_.memoryTypes[*type].propertyFlags & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT)
    VK_RETURN_IF_ERROR(vkMapMemory(device_, b.memory_, 0, VK_WHOLE_SIZE, 0, &b.mapped_));
  return b;
}

Result<Buffer> Device::create_buffer(VkDeviceSize bytes, bool host_visible_required) const {
  constexpr VkBufferUsageFlags usage =
      VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  constexpr VkMemoryPropertyFlags shared = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT |
                                           VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  constexpr VkMemoryPropertyFlags host = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  // Discrete GPUs: small host-visible device-local heaps (BAR) are better left alone, so plain
  // device-local memory is used there and data moves through staging copies.
  bool unified = info_.type != VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU;
  if (host_visible_required) return make_buffer(bytes, usage, host, host);
  if (unified) return make_buffer(bytes, usage, shared, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  return make_buffer(bytes, usage, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, host);
}

Status Device::upload(Buffer& dst, const void* src, size_t bytes) const {
  if (bytes > dst.size()) return error("upload of " + std::to_string(bytes) + " bytes into a buffer of " +
                                       std::to_string(dst.size()));
  if (bytes == 0) return ok_status();
  if (dst.mapped()) {
    std::memcpy(dst.mapped(), src, bytes);
    return ok_status();
  }
  FX_ASSIGN_OR_RETURN(Buffer staging, create_buffer(bytes, /*host_visible_required=*/true));
  std::memcpy(staging.mapped(), src, bytes);
  return run_commands([&](VkCommandBuffer cb) {
    VkBufferCopy region{0, 0, bytes};
    vkCmdCopyBuffer(cb, staging.handle(), dst.handle(), 1, &region);
  });
}

Status Device::download(const Buffer& src, void* dst, size_t bytes) const {
  if (bytes > src.size()) return error("download of " + std::to_string(bytes) + " bytes from a buffer of " +
                                       std::to_string(src.size()));
  if (bytes == 0) return ok_status();
  if (src.mapped()) {
    std::memcpy(dst, src.mapped(), bytes);
    return ok_status();
  }
  FX_ASSIGN_OR_RETURN(Buffer staging, create_buffer(bytes, /*host_visible_required=*/true));
  FX_RETURN_IF_ERROR(run_commands([&](VkCommandBuffer cb) {
    VkBufferCopy region{0, 0, bytes};
    vkCmdCopyBuffer(cb, src.handle(), staging.handle(), 1, &region);
  }));
  std::memcpy(dst, staging.mapped(), bytes);
  return ok_status();
}

Status Device::run_commands(const std::function<void(VkCommandBuffer)>& record) const {
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = pool_;
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  VkCommandBuffer cb;
  VK_RETURN_IF_ERROR(vkAllocateCommandBuffers(device_, &ai, &cb));
  struct Free {
    VkDevice d; VkCommandPool p; VkCommandBuffer c;
    ~Free() { vkFreeCommandBuffers(d, p, 1, &c); }
  } free_cb{device_, pool_, cb};
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  VK_RETURN_IF_ERROR(vkBeginCommandBuffer(cb, &bi));
  record(cb);
  VK_RETURN_IF_ERROR(vkEndCommandBuffer(cb));

  VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  VkFence fence;
  VK_RETURN_IF_ERROR(vkCreateFence(device_, &fci, nullptr, &fence));
  struct FreeFence {
    VkDevice d; VkFence f;
    ~FreeFence() { vkDestroyFence(d, f, nullptr); }
  } free_fence{device_, fence};
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cb;
  VK_RETURN_IF_ERROR(vkQueueSubmit(queue_, 1, &si, fence));
  VK_RETURN_IF_ERROR(vkWaitForFences(device_, 1, &fence, VK_TRUE, UINT64_MAX));
  return ok_status();
}

}  // namespace facexfer::vk
