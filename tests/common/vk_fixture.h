// A GoogleTest fixture for GPU tests: one Vulkan context per test suite, always with the Khronos
// validation layer on; every test fails if any validation warning or error was reported while
// it ran. The device is chosen as the CLI would ($FACEXFER_DEVICE picks another).
#pragma once

#include <gtest/gtest.h>

#include <memory>

#include "host/core/context.h"

namespace facexfer::testing {

class VulkanTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite();
  static void TearDownTestSuite();
  void SetUp() override;
  void TearDown() override;

  static const vk::Device& device() { return *context_->device; }
  static const vk::Instance& instance() { return *context_->instance; }

 private:
  static std::unique_ptr<vk::Context> context_;
  int messages_at_start_ = 0;
};

// Validation-on options that count messages (the fixture reads the count).
vk::InstanceOptions validation_options();

}  // namespace facexfer::testing
