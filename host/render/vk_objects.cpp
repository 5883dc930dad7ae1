#include "host/render/vk_objects.h"

#include "host/core/vk_error.h"

namespace facexfer::render {

Result<uint32_t> find_memory_type(const vk::Device& device, uint32_t bits, VkMemoryPropertyFlags want) {
  VkPhysicalDeviceMemoryProperties props;
  vkGetPhysicalDeviceMemoryProperties(device.instance().physical_device(device.info().index), &props);
  for (uint32_t i = 0; i < props.memoryTypeCount; ++i) {
    if ((bits & (1u << i)) && (props.memoryTypes[i].propertyFlags & want) == want) return i;
  }
  return error("no Vulkan memory type with flags " + std::to_string(want) + " on " + device.info().name);
}

Result<Image> Image::create(const vk::Device& device, VkFormat format, uint32_t width, uint32_t height,
                            VkImageUsageFlags usage, VkImageAspectFlags aspect) {
  const VkDevice dev = device.handle();
  Image img;
  img.format_ = format;
  img.width_ = width;
  img.height_ = height;

  VkImageCreateInfo ci{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  ci.imageType = VK_IMAGE_TYPE_2D;
  ci.format = format;
  ci.extent = {width, height, 1};
  ci.mipLevels = 1;
  ci.arrayLayers = 1;
  ci.samples = VK_SAMPLE_COUNT_1_BIT;
  ci.tiling = VK_IMAGE_TILING_OPTIMAL;
  ci.usage = usage;
  ci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  ci.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  VkImage image = VK_NULL_HANDLE;
  VK_RETURN_IF_ERROR(vkCreateImage(dev, &ci, nullptr, &image));
  img.image_ = VkImageHandle(dev, image);

  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(dev, image, &req);
  FX_ASSIGN_OR_RETURN(uint32_t type, find_memory_type(device, req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT));
  VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  ai.allocationSize = req.size;
  ai.memoryTypeIndex = type;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VK_RETURN_IF_ERROR(vkAllocateMemory(dev, &ai, nullptr, &memory));
  img.memory_ = DeviceMemory(dev, memory);
  VK_RETURN_IF_ERROR(vkBindImageMemory(dev, image, memory, 0));

  VkImageViewCreateInfo vi{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
  vi.image = image;
  vi.viewType = VK_IMAGE_VIEW_TYPE_2D;
  vi.format = format;
  vi.subresourceRange = {aspect, 0, 1, 0, 1};
  VkImageView view = VK_NULL_HANDLE;
  VK_RETURN_IF_ERROR(vkCreateImageView(dev, &vi, nullptr, &view));
  img.view_ = ImageView(dev, view);
  return img;
}

Result<HostBuffer> HostBuffer::create(const vk::Device& device, VkDeviceSize bytes, VkBufferUsageFlags usage) {
  const VkDevice dev = device.handle();
  HostBuffer b;
  b.device_ = dev;
  b.size_ = bytes == 0 ? 4 : bytes;  // a zero-sized buffer is invalid; empty inputs still bind
  VkBufferCreateInfo ci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  ci.size = b.size_;
  ci.usage = usage;
  ci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  VkBuffer buffer = VK_NULL_HANDLE;
  VK_RETURN_IF_ERROR(vkCreateBuffer(dev, &ci, nullptr, &buffer));
  b.buffer_ = VkBufferHandle(dev, buffer);

  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(dev, buffer, &req);
  FX_ASSIGN_OR_RETURN(uint32_t type,
                      find_memory_type(device, req.memoryTypeBits,
                                       VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT));
  VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  ai.allocationSize = req.size;
  ai.memoryTypeIndex = type;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VK_RETURN_IF_ERROR(vkAllocateMemory(dev, &ai, nullptr, &memory));
  b.memory_ = DeviceMemory(dev, memory);
  VK_RETURN_IF_ERROR(vkBindBufferMemory(dev, buffer, memory, 0));
  VK_RETURN_IF_ERROR(vkMapMemory(dev, memory, 0, VK_WHOLE_SIZE, 0, &b.mapped_));
  return b;
}

}  // namespace facexfer::render
