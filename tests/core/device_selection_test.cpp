// Device selection without a GPU (vk-bootstrap style: the reasons for rejection are returned).
#include <gtest/gtest.h>

#include "host/core/instance.h"

namespace facexfer::vk {
namespace {

PhysicalDeviceInfo fake(uint32_t index, const std::string& name, VkPhysicalDeviceType type, int queue = 0) {
  PhysicalDeviceInfo d;
  d.index = index;
  d.name = name;
  d.type = type;
  d.api_version = VK_API_VERSION_1_2;
  d.compute_queue_family = queue;
  return d;
}

const std::vector<PhysicalDeviceInfo> kMachine = {
    fake(0, "llvmpipe (LLVM 15.0.6, 256 bits)", VK_PHYSICAL_DEVICE_TYPE_CPU),
    fake(1, "Intel(R) UHD Graphics 630", VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU),
    fake(2, "NVIDIA H100 80GB HBM3", VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU),
};

TEST(ChooseDevice, PrefersDiscreteThenIntegratedThenCpu) {
  auto c = choose_device(kMachine, "");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->index, 2u);
  EXPECT_EQ(c->rejected.size(), 2u);
  auto no_discrete = std::vector<PhysicalDeviceInfo>(kMachine.begin(), kMachine.begin() + 2);
  EXPECT_EQ(choose_device(no_discrete, "")->index, 1u);
  auto only_cpu = std::vector<PhysicalDeviceInfo>(kMachine.begin(), kMachine.begin() + 1);
  EXPECT_EQ(choose_device(only_cpu, "")->index, 0u);
}

TEST(ChooseDevice, ByIndexAndByNameIgnoringCase) {
  EXPECT_EQ(choose_device(kMachine, "0")->index, 0u);
  EXPECT_EQ(choose_device(kMachine, "LLVMPIPE")->index, 0u);
  EXPECT_EQ(choose_device(kMachine, "intel")->index, 1u);
}

TEST(ChooseDevice, NoMatchSaysWhyForEachDevice) {
  auto c = choose_device(kMachine, "radeon");
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("no Vulkan device matches 'radeon'"), std::string::npos);
  EXPECT_NE(c.status().message().find("NVIDIA H100 80GB HBM3: name does not contain"), std::string::npos);
  EXPECT_FALSE(choose_device(kMachine, "7").ok());
  EXPECT_FALSE(choose_device({}, "").ok());
}

TEST(ChooseDevice, SkipsDevicesWithoutComputeQueue) {
  auto devices = kMachine;
  devices[2].compute_queue_family = -1;
  auto c = choose_device(devices, "");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->index, 1u);
  bool said = false;
  for (const auto& r : c->rejected) said |= r.find("no compute queue") != std::string::npos;
  EXPECT_TRUE(said);
}

}  // namespace
}  // namespace facexfer::vk
