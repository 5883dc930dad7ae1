// Vulkan results as Status values: the message names the failed call and its VkResult.
#pragma once

#include <vulkan/vulkan.h>

#include <string>

#include "host/core/status.h"

namespace facexfer::vk {

const char* result_name(VkResult r);

inline Status check(VkResult r, const char* call) {
  if (r == VK_SUCCESS) return ok_status();
  return error(std::string(call) + " failed: " + result_name(r));
}

}  // namespace facexfer::vk

// VK_RETURN_IF_ERROR(vkCreateBuffer(...)): returns a Status naming the call on failure.
#define VK_RETURN_IF_ERROR(call) FX_RETURN_IF_ERROR(::facexfer::vk::check((call), #call))
