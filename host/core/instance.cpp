#include "host/core/instance.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <iostream>

#include "host/core/vk_error.h"

namespace facexfer::vk {

InstanceOptions default_instance_options() {
  InstanceOptions o;
  const char* env = std::getenv("FACEXFER_VALIDATION");
  o.validation = env && std::strcmp(env, "0") != 0 && *env;
  return o;
}

const char* device_type_name(VkPhysicalDeviceType type) {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete GPU";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated GPU";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual GPU";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "CPU";
    default: return "other";
  }
}

namespace {

VKAPI_ATTR VkBool32 VKAPI_CALL debug_callback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                              VkDebugUtilsMessageTypeFlagsEXT,
                                              const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
  auto* state = static_cast<Instance::MessengerState*>(user);
  if (severity < VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) return VK_FALSE;
  state->count.fetch_add(1);
  std::string msg = std::string("Vulkan validation: ") + (data && data->pMessage ? data->pMessage : "?");
  if (state->on_message) state->on_message(msg);
  else std::cerr << msg << "\n";
  return VK_FALSE;
}

bool layer_available(const char* name) {
  uint32_t n = 0;
  vkEnumerateInstanceLayerProperties(&n, nullptr);
  std::vector<VkLayerProperties> layers(n);
  vkEnumerateInstanceLayerProperties(&n, layers.data());
  return std::any_of(layers.begin(), layers.end(), [&](const auto& l) { return std::strcmp(l.layerName, name) == 0; });
}

PhysicalDeviceInfo read_info(VkPhysicalDevice pd, uint32_t index) {
  PhysicalDeviceInfo info;
  info.index = index;
  VkPhysicalDeviceSubgroupProperties subgroup{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES};
  VkPhysicalDeviceDriverProperties driver{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
  subgroup.pNext = &driver;
  VkPhysicalDeviceProperties2 props{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
  props.pNext = &subgroup;
  vkGetPhysicalDeviceProperties2(pd, &props);
  const auto& p = props.properties;
  info.name = p.deviceName;
  info.type = p.deviceType;
  info.api_version = p.apiVersion;
  info.driver = std::string(driver.driverName) + " " + driver.driverInfo;
  info.timestamp_period_ns = p.limits.timestampPeriod;
  info.subgroup_size = subgroup.subgroupSize;
  info.max_workgroup_invocations = p.limits.maxComputeWorkGroupInvocations;
  info.max_workgroup_count_x = p.limits.maxComputeWorkGroupCount[0];
  info.max_push_constants_size = p.limits.maxPushConstantsSize;
  info.max_storage_buffer_range = p.limits.maxStorageBufferRange;

  uint32_t nq = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &nq, nullptr);
  std::vector<VkQueueFamilyProperties> q(nq);
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &nq, q.data());
  // Prefer a family with graphics as well as compute: the offscreen renderer (host/render) runs on
  // the same queue as the kernels, and on NVIDIA the compute-only family has no graphics.
  for (int pass = 0; pass < 2 && info.compute_queue_family < 0; ++pass)
    for (uint32_t i = 0; i < nq; ++i) {
      bool compute = q[i].queueFlags & VK_QUEUE_COMPUTE_BIT;
      bool graphics = q[i].queueFlags & VK_QUEUE_GRAPHICS_BIT;
      if (compute && (pass == 1 || graphics)) {
        info.compute_queue_family = static_cast<int32_t>(i);
        info.timestamp_valid_bits = q[i].timestampValidBits;
        break;
      }
    }
  VkPhysicalDeviceMemoryProperties mem;
  vkGetPhysicalDeviceMemoryProperties(pd, &mem);
  for (uint32_t h = 0; h < mem.memoryHeapCount; ++h)
    if (mem.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT)
      info.device_local_bytes = std::max<uint64_t>(info.device_local_bytes, mem.memoryHeaps[h].size);
  return info;
}

}  // namespace

Result<Instance> Instance::create(const InstanceOptions& options) {
  Instance inst;
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "facexfer";
  app.apiVersion = VK_API_VERSION_1_2;

  std::vector<const char*> layers, extensions;
  if (options.validation) {
    if (!layer_available("VK_LAYER_KHRONOS_validation"))
      return error("validation was asked for but VK_LAYER_KHRONOS_validation is not installed "
                   "(Debian package vulkan-validationlayers)");
    layers.push_back("VK_LAYER_KHRONOS_validation");
    extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  }
  VkInstanceCreateInfo ci{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  ci.pApplicationInfo = &app;
  ci.enabledLayerCount = static_cast<uint32_t>(layers.size());
  ci.ppEnabledLayerNames = layers.data();
  ci.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
  ci.ppEnabledExtensionNames = extensions.data();

  inst.state_ = std::make_unique<MessengerState>();
  inst.state_->on_message = options.on_message;
  VkDebugUtilsMessengerCreateInfoEXT dci{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
  dci.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  dci.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                    VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  dci.pfnUserCallback = debug_callback;
  dci.pUserData = inst.state_.get();
  if (options.validation) ci.pNext = &dci;  // also catches messages from vkCreateInstance itself

  VkResult r = vkCreateInstance(&ci, nullptr, &inst.instance_);
  if (r == VK_ERROR_INCOMPATIBLE_DRIVER)
    return error("no Vulkan driver found (vkCreateInstance: VK_ERROR_INCOMPATIBLE_DRIVER); install "
                 "mesa-vulkan-drivers for the CPU driver lavapipe, or use --cpu");
  VK_RETURN_IF_ERROR(r);

  if (options.validation) {
    auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(inst.instance_, "vkCreateDebugUtilsMessengerEXT"));
    if (!create) return error("vkCreateDebugUtilsMessengerEXT is not available");
    VK_RETURN_IF_ERROR(create(inst.instance_, &dci, nullptr, &inst.messenger_));
  }

  uint32_t n = 0;
  VK_RETURN_IF_ERROR(vkEnumeratePhysicalDevices(inst.instance_, &n, nullptr));
  inst.physical_.resize(n);
  VK_RETURN_IF_ERROR(vkEnumeratePhysicalDevices(inst.instance_, &n, inst.physical_.data()));
  for (uint32_t i = 0; i < n; ++i) inst.devices_.push_back(read_info(inst.physical_[i], i));
  return inst;
}

Instance::Instance(Instance&& o) noexcept { *this = std::move(o); }

Instance& Instance::operator=(Instance&& o) noexcept {
  if (this != &o) {
    this->~Instance();
    instance_ = std::exchange(o.instance_, VK_NULL_HANDLE);
    messenger_ = std::exchange(o.messenger_, VK_NULL_HANDLE);
    state_ = std::move(o.state_);
    physical_ = std::move(o.physical_);
    devices_ = std::move(o.devices_);
  }
  return *this;
}

Instance::~Instance() {
  if (messenger_ != VK_NULL_HANDLE) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy) destroy(instance_, messenger_, nullptr);
    messenger_ = VK_NULL_HANDLE;
  }
  if (instance_ != VK_NULL_HANDLE) vkDestroyInstance(instance_, nullptr);
  instance_ = VK_NULL_HANDLE;
}

namespace {
int type_rank(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 0;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 1;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 3;
    default: return 4;
  }
}
std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
}  // namespace

Result<DeviceChoice> choose_device(const std::vector<PhysicalDeviceInfo>& devices, const std::string& wanted) {
  DeviceChoice choice;
  if (devices.empty()) return error("no Vulkan device found; install mesa-vulkan-drivers (lavapipe) or use --cpu");
  bool numeric = !wanted.empty() && std::all_of(wanted.begin(), wanted.end(), ::isdigit);
  int best = -1;  // position in `devices`
  for (size_t i = 0; i < devices.size(); ++i) {
    const auto& d = devices[i];
    std::string why;
    if (d.compute_queue_family < 0) why = "no compute queue";
    else if (d.api_version < VK_API_VERSION_1_1) why = "Vulkan 1.1 is needed";
    else if (numeric && d.index != std::stoul(wanted)) why = "not device " + wanted;
    else if (!numeric && !wanted.empty() && lower(d.name).find(lower(wanted)) == std::string::npos)
      why = "name does not contain '" + wanted + "'";
    if (!why.empty()) {
      choice.rejected.push_back(d.name + ": " + why);
      continue;
    }
    if (best < 0 || type_rank(d.type) < type_rank(devices[best].type)) {
      if (best >= 0) choice.rejected.push_back(devices[best].name + ": a better device type is present");
      best = static_cast<int>(i);
    } else {
      choice.rejected.push_back(d.name + ": a better device type is present");
    }
  }
  if (best < 0) {
    std::string msg = wanted.empty() ? "no usable Vulkan device" : "no Vulkan device matches '" + wanted + "'";
    for (const auto& r : choice.rejected) msg += "\n  " + r;
    return error(msg);
  }
  choice.index = devices[best].index;
  return choice;
}

}  // namespace facexfer::vk
