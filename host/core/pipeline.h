// Compute pipelines from embedded SPIR-V, and the command recording that runs them.
//
// The one generic binding path: every kernel's shader declares its storage buffers as
// `layout(set = 0, binding = i) buffer ...` for i = 0..num_buffers-1 and at most one push-constant
// block; a dispatch passes the buffers in that order. A kernel therefore declares only what is its
// own (its SPIR-V, its buffer count, its push-constant struct, its specialization constants).
#pragma once

#include <vulkan/vulkan.h>

#include <initializer_list>
#include <span>
#include <string>
#include <vector>

#include "host/core/device.h"
#include "host/core/status.h"

namespace facexfer::vk {

struct PipelineDesc {
  std::string name;                     // for messages and profiles
  std::span<const uint32_t> spirv;      // from shaders/<name>.spv.h
  uint32_t num_buffers = 0;             // bindings 0..num_buffers-1, all storage buffers
  uint32_t push_constant_bytes = 0;     // 0: none; a multiple of 4, <= the device's limit
  std::vector<uint32_t> specialization; // constant_id i gets specialization[i] (32-bit each)
};

class ComputePipeline {
 public:
  static Result<ComputePipeline> create(const Device& device, const PipelineDesc& desc);
  ComputePipeline(ComputePipeline&&) noexcept;
  ComputePipeline& operator=(ComputePipeline&&) noexcept;
  ComputePipeline(const ComputePipeline&) = delete;
  ComputePipeline& operator=(const ComputePipeline&) = delete;
  ~ComputePipeline();

  VkPipeline handle() const { return pipeline_; }
  VkPipelineLayout layout() const { return layout_; }
  VkDescriptorSetLayout set_layout() const { return set_layout_; }
  uint32_t num_buffers() const { return num_buffers_; }
  uint32_t push_constant_bytes() const { return push_bytes_; }
  const std::string& name() const { return name_; }

 private:
  ComputePipeline() = default;
  VkDevice device_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
  uint32_t num_buffers_ = 0;
  uint32_t push_bytes_ = 0;
  std::string name_;
};

// A query pool of GPU timestamps (nanoseconds apart by the device's period).
class TimestampPool {
 public:
  // Fails when the device's compute queue has no timestamp support.
  static Result<TimestampPool> create(const Device& device, uint32_t count);
  TimestampPool(TimestampPool&&) noexcept;
  TimestampPool& operator=(TimestampPool&&) noexcept;
  TimestampPool(const TimestampPool&) = delete;
  TimestampPool& operator=(const TimestampPool&) = delete;
  ~TimestampPool();

  VkQueryPool handle() const { return pool_; }
  uint32_t count() const { return count_; }
  // Milliseconds between consecutive written queries: element i is query i+1 minus query i.
  Result<std::vector<double>> read_intervals_ms() const;

 private:
  TimestampPool() = default;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueryPool pool_ = VK_NULL_HANDLE;
  uint32_t count_ = 0;
  double period_ns_ = 1;
  uint64_t mask_ = ~0ull;
};

// One primary command buffer and the descriptor sets its dispatches use. Record with begin(),
// dispatch()..., then submit_and_wait(); begin() again reuses everything. Each dispatch is
// followed by a compute->compute (and ->transfer) memory barrier, so consecutive dispatches see
// each other's writes without each kernel writing its own barriers.
class Commands {
 public:
  static Result<Commands> create(const Device& device);
  Commands(Commands&&) noexcept;
  Commands& operator=(Commands&&) noexcept;
  Commands(const Commands&) = delete;
  Commands& operator=(const Commands&) = delete;
  ~Commands();

  Status begin();
  // Binds `buffers` to bindings 0..n-1 (n must equal pipeline.num_buffers()), pushes `push_bytes`
  // of `push` (must equal pipeline.push_constant_bytes()), and dispatches groups (x, y, z).
  Status dispatch(const ComputePipeline& pipeline, std::initializer_list<const Buffer*> buffers, const void* push,
                  size_t push_bytes, uint32_t groups_x, uint32_t groups_y = 1, uint32_t groups_z = 1);
  template <typename Push>
  Status dispatch(const ComputePipeline& pipeline, std::initializer_list<const Buffer*> buffers, const Push& push,
                  uint32_t groups_x, uint32_t groups_y = 1, uint32_t groups_z = 1) {
    return dispatch(pipeline, buffers, &push, sizeof(Push), groups_x, groups_y, groups_z);
  }
  void copy(const Buffer& src, Buffer& dst, VkDeviceSize bytes);
  void fill(Buffer& dst, uint32_t value);
  void reset_timestamps(const TimestampPool& pool);
  void timestamp(const TimestampPool& pool, uint32_t query);
  Status submit_and_wait();

  VkCommandBuffer handle() const { return cb_; }

 private:
  Commands() = default;
  Result<VkDescriptorSet> allocate_set(VkDescriptorSetLayout layout);
  void barrier();

  const Device* device_ = nullptr;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkCommandBuffer cb_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  std::vector<VkDescriptorPool> descriptor_pools_;  // grown on demand, reset by begin()
  size_t current_pool_ = 0;
  bool recording_ = false;
};

// Workgroups needed to cover n items at `local_size` per group.
inline uint32_t group_count(uint64_t n, uint32_t local_size) {
  return static_cast<uint32_t>((n + local_size - 1) / local_size);
}

}  // namespace facexfer::vk
