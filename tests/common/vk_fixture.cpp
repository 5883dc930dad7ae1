#include "tests/common/vk_fixture.h"

#include <cstdlib>
#include <iostream>

namespace facexfer::testing {

std::unique_ptr<vk::Context> VulkanTest::context_;

vk::InstanceOptions validation_options() {
  vk::InstanceOptions o;
  o.validation = true;
  o.on_message = [](const std::string& m) { std::cerr << m << "\n"; };
  return o;
}

void VulkanTest::SetUpTestSuite() {
  if (context_) return;
  const char* wanted = std::getenv("FACEXFER_DEVICE");
  auto ctx = vk::Context::create(wanted ? wanted : "", validation_options());
  ASSERT_TRUE(ctx.ok()) << ctx.status().message();
  context_ = std::make_unique<vk::Context>(std::move(ctx).value());
  std::cerr << "[vulkan] device: " << context_->device->info().name << " ("
            << vk::device_type_name(context_->device->info().type) << ")\n";
}

void VulkanTest::TearDownTestSuite() { context_.reset(); }

void VulkanTest::SetUp() {
  ASSERT_NE(context_, nullptr) << "no Vulkan context";
  messages_at_start_ = context_->instance->validation_message_count();
}

void VulkanTest::TearDown() {
  if (!context_) return;
  EXPECT_EQ(context_->instance->validation_message_count(), messages_at_start_)
      << "the Vulkan validation layer reported problems during this test (see stderr)";
}

}  // namespace facexfer::testing
