// The Vulkan compute core on the real driver (lavapipe in CI), validation layer on.
#include <gtest/gtest.h>

#include <numeric>

#include "host/core/pipeline.h"
#include "host/core/vk_error.h"
#include "shaders/test_axpy.spv.h"
#include "tests/common/vk_fixture.h"

namespace facexfer {
namespace {

using testing::VulkanTest;

struct AxpyPush {
  float a;
  uint32_t n;
};

class CoreTest : public VulkanTest {};

TEST_F(CoreTest, BufferRoundTripKeepsEveryByte) {
  std::vector<float> data(1 << 20);
  std::iota(data.begin(), data.end(), -1000.0f);
  auto buf = device().create_buffer_from(std::span<const float>(data));
  ASSERT_TRUE(buf.ok()) << buf.status().message();
  std::vector<float> back(data.size(), 0.0f);
  ASSERT_TRUE(device().read_into(*buf, std::span<float>(back)).ok());
  EXPECT_EQ(back, data);
}

TEST_F(CoreTest, UploadLargerThanBufferIsAnError) {
  auto buf = device().create_buffer(16);
  ASSERT_TRUE(buf.ok());
  std::vector<float> data(8);
  Status s = device().upload(*buf, data.data(), data.size() * 4);
  EXPECT_FALSE(s.ok());
}

TEST_F(CoreTest, PushAndSpecializationConstantsReachTheShader) {
  constexpr uint32_t n = 1000;  // not a multiple of the workgroup size
  auto pipe = vk::ComputePipeline::create(device(), {"test_axpy", spirv::test_axpy, 2, sizeof(AxpyPush), {64, 7}});
  ASSERT_TRUE(pipe.ok()) << pipe.status().message();
  std::vector<float> x(n), y(n);
  for (uint32_t i = 0; i < n; ++i) x[i] = float(i), y[i] = 1.0f;
  auto bx = device().create_buffer_from(std::span<const float>(x));
  auto by = device().create_buffer_from(std::span<const float>(y));
  ASSERT_TRUE(bx.ok() && by.ok());
  auto cmd = vk::Commands::create(device());
  ASSERT_TRUE(cmd.ok()) << cmd.status().message();
  // Two dispatches in one submission: the second must see the first's writes (the barrier).
  ASSERT_TRUE(cmd->begin().ok());
  ASSERT_TRUE(cmd->dispatch(*pipe, {&*bx, &*by}, AxpyPush{2.0f, n}, vk::group_count(n, 64)).ok());
  ASSERT_TRUE(cmd->dispatch(*pipe, {&*bx, &*by}, AxpyPush{0.5f, n}, vk::group_count(n, 64)).ok());
  ASSERT_TRUE(cmd->submit_and_wait().ok());
  std::vector<float> out(n);
  ASSERT_TRUE(device().read_into(*by, std::span<float>(out)).ok());
  for (uint32_t i = 0; i < n; ++i) ASSERT_FLOAT_EQ(out[i], 1.0f + 2.5f * float(i) + 14.0f) << "at " << i;

  // The same Commands object records and runs again after a submission.
  ASSERT_TRUE(cmd->begin().ok());
  ASSERT_TRUE(cmd->dispatch(*pipe, {&*bx, &*by}, AxpyPush{1.0f, n}, vk::group_count(n, 64)).ok());
  ASSERT_TRUE(cmd->submit_and_wait().ok());
  ASSERT_TRUE(device().read_into(*by, std::span<float>(out)).ok());
  EXPECT_FLOAT_EQ(out[10], 1.0f + 3.5f * 10 + 21.0f);
}

TEST_F(CoreTest, ManyDispatchesOutgrowOneDescriptorPool) {
  constexpr uint32_t n = 64;
  auto pipe = vk::ComputePipeline::create(device(), {"test_axpy", spirv::test_axpy, 2, sizeof(AxpyPush), {64, 0}});
  ASSERT_TRUE(pipe.ok());
  std::vector<float> x(n, 1.0f), y(n, 0.0f);
  auto bx = device().create_buffer_from(std::span<const float>(x));
  auto by = device().create_buffer_from(std::span<const float>(y));
  auto cmd = vk::Commands::create(device());
  ASSERT_TRUE(cmd->begin().ok());
  for (int k = 0; k < 200; ++k) ASSERT_TRUE(cmd->dispatch(*pipe, {&*bx, &*by}, AxpyPush{1.0f, n}, 1).ok());
  ASSERT_TRUE(cmd->submit_and_wait().ok());
  std::vector<float> out(n);
  ASSERT_TRUE(device().read_into(*by, std::span<float>(out)).ok());
  EXPECT_FLOAT_EQ(out[0], 200.0f);
}

TEST_F(CoreTest, WrongBufferCountIsAnErrorNamingTheKernel) {
  auto pipe = vk::ComputePipeline::create(device(), {"test_axpy", spirv::test_axpy, 2, sizeof(AxpyPush), {64, 0}});
  ASSERT_TRUE(pipe.ok());
  auto b = device().create_buffer(64);
  auto cmd = vk::Commands::create(device());
  ASSERT_TRUE(cmd->begin().ok());
  Status s = cmd->dispatch(*pipe, {&*b}, AxpyPush{1.0f, 1}, 1);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("test_axpy"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("1 buffers given"), std::string::npos) << s.message();
  uint32_t wrong_push = 0;
  s = cmd->dispatch(*pipe, {&*b, &*b}, wrong_push, 1);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("push-constant"), std::string::npos) << s.message();
  ASSERT_TRUE(cmd->submit_and_wait().ok());
}

TEST_F(CoreTest, TimestampsMeasureAPositiveInterval) {
  if (device().info().timestamp_valid_bits == 0) {
    auto pool = vk::TimestampPool::create(device(), 2);
    EXPECT_FALSE(pool.ok());  // and says why
    return;
  }
  constexpr uint32_t n = 1 << 20;
  auto pipe = vk::ComputePipeline::create(device(), {"test_axpy", spirv::test_axpy, 2, sizeof(AxpyPush), {64, 0}});
  auto bx = device().create_buffer(n * 4), by = device().create_buffer(n * 4);
  auto pool = vk::TimestampPool::create(device(), 2);
  ASSERT_TRUE(pool.ok()) << pool.status().message();
  auto cmd = vk::Commands::create(device());
  ASSERT_TRUE(cmd->begin().ok());
  cmd->fill(*bx, 0);
  cmd->fill(*by, 0);
  cmd->reset_timestamps(*pool);
  cmd->timestamp(*pool, 0);
  ASSERT_TRUE(cmd->dispatch(*pipe, {&*bx, &*by}, AxpyPush{1.0f, n}, vk::group_count(n, 64)).ok());
  cmd->timestamp(*pool, 1);
  ASSERT_TRUE(cmd->submit_and_wait().ok());
  auto ms = pool->read_intervals_ms();
  ASSERT_TRUE(ms.ok()) << ms.status().message();
  ASSERT_EQ(ms->size(), 1u);
  EXPECT_GT((*ms)[0], 0.0);
  EXPECT_LT((*ms)[0], 10000.0);
}

// The validation wiring itself: a deliberately invalid call must be reported and counted, or the
// "no validation message" checks of every other test would prove nothing.
TEST(ValidationLayer, ReportsAnInvalidCall) {
  int seen = 0;
  vk::InstanceOptions o;
  o.validation = true;
  o.on_message = [&](const std::string&) { ++seen; };
  auto ctx = vk::Context::create("", o);
  ASSERT_TRUE(ctx.ok()) << ctx.status().message();
  VkBufferCreateInfo ci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  ci.size = 0;  // VUID-VkBufferCreateInfo-size-00912: size must be greater than 0
  ci.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  VkBuffer b = VK_NULL_HANDLE;
  VkResult r = vkCreateBuffer(ctx->device->handle(), &ci, nullptr, &b);
  if (r == VK_SUCCESS && b) vkDestroyBuffer(ctx->device->handle(), b, nullptr);
  EXPECT_GE(ctx->instance->validation_message_count(), 1);
  EXPECT_GE(seen, 1);
}

TEST(VkError, NamesTheCallAndTheResult) {
  Status s = vk::check(VK_ERROR_OUT_OF_DEVICE_MEMORY, "vkAllocateMemory");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "vkAllocateMemory failed: VK_ERROR_OUT_OF_DEVICE_MEMORY");
  EXPECT_TRUE(vk::check(VK_SUCCESS, "x").ok());
}

}  // namespace
}  // namespace facexfer
