// facexfer devices: every Vulkan device, its type and the limits the kernels care about.
#include <iostream>

#include "host/cli/cli.h"
#include "host/core/instance.h"

namespace facexfer::cli {
namespace {

int run_devices(const Args& args) {
  auto instance = vk::Instance::create();
  if (!instance.ok()) return fail("devices", instance.status());
  const auto& devices = instance->devices();
  auto chosen = vk::choose_device(devices, args.get_or("device", ""));
  for (const auto& d : devices) {
    bool is_chosen = chosen.ok() && chosen->index == d.index;
    std::cout << (is_chosen ? "* " : "  ") << d.index << ": " << d.name << "\n"
              << "      type: " << vk::device_type_name(d.type) << ", Vulkan " << VK_API_VERSION_MAJOR(d.api_version)
              << "." << VK_API_VERSION_MINOR(d.api_version) << "." << VK_API_VERSION_PATCH(d.api_version)
              << ", driver: " << d.driver << "\n"
              << "      compute queue family: " << d.compute_queue_family
              << ", timestamps: " << (d.timestamp_valid_bits ? "yes" : "no") << " (" << d.timestamp_period_ns
              << " ns/tick)\n"
              << "      subgroup size: " << d.subgroup_size << ", max workgroup invocations: "
              << d.max_workgroup_invocations << ", max workgroups x: " << d.max_workgroup_count_x << "\n"
              << "      push constants: " << d.max_push_constants_size << " B, max storage buffer: "
              << (d.max_storage_buffer_range >> 20) << " MiB, device-local memory: " << (d.device_local_bytes >> 20)
              << " MiB\n";
  }
  if (!chosen.ok()) return fail("devices", chosen.status());
  if (!args.get("device") && devices[chosen->index].type == VK_PHYSICAL_DEVICE_TYPE_CPU)
    std::cout << "(* = the device picked by default; it is a CPU driver, so the compute commands (map, transfer,\n"
                 " evaluate, demo) run the CPU reference instead unless --device names it; render and\n"
                 " landmarks draw with it)\n";
  else
    std::cout << "(* = the device facexfer uses" << (args.get("device") ? " with this --device" : " by default")
              << "; --device X picks another, --cpu the CPU reference)\n";
  return kExitOk;
}

const Register reg({"devices", "list the Vulkan devices, their types and limits",
                    "usage: facexfer devices [--device X]\n\n"
                    "Lists every Vulkan device with its type (discrete / integrated GPU, CPU driver such as\n"
                    "lavapipe) and the limits the kernels use, and marks the one facexfer picks.\n\n"
                    "  --device X   show which device X (an index or part of a name) selects\n",
                    {}, {"device"}, run_devices});

}  // namespace
}  // namespace facexfer::cli
