#include "host/core/pipeline.h"

#include <utility>

#include "host/core/vk_error.h"

namespace facexfer::vk {

// ------------------------------------------------------------------------------ ComputePipeline
Result<ComputePipeline> ComputePipeline::create(const Device& device, const PipelineDesc& desc) {
  if (desc.spirv.empty()) return error("pipeline '" + desc.name + "': empty SPIR-V");
  if (desc.push_constant_bytes % 4 || desc.push_constant_bytes > device.info().max_push_constants_size)
    return error("pipeline '" + desc.name + "': push constants of " + std::to_string(desc.push_constant_bytes) +
                 " bytes (a multiple of 4 up to " + std::to_string(device.info().max_push_constants_size) + ")");
  ComputePipeline p;
  p.device_ = device.handle();
  p.num_buffers_ = desc.num_buffers;
  p.push_bytes_ = desc.push_constant_bytes;
  p.name_ = desc.name;
  const std::string ctx = "pipeline '" + desc.name + "'";

  std::vector<VkDescriptorSetLayoutBinding> bindings(desc.num_buffers);
  for (uint32_t i = 0; i < desc.num_buffers; ++i)
    bindings[i] = {i, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
  VkDescriptorSetLayoutCreateInfo lci{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  lci.bindingCount = desc.num_buffers;
  lci.pBindings = bindings.data();
  FX_RETURN_IF_ERROR(check(vkCreateDescriptorSetLayout(p.device_, &lci, nullptr, &p.set_layout_),
                           "vkCreateDescriptorSetLayout").with_context(ctx));

  VkPushConstantRange range{VK_SHADER_STAGE_COMPUTE_BIT, 0, desc.push_constant_bytes};
  VkPipelineLayoutCreateInfo plci{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  plci.setLayoutCount = 1;
  plci.pSetLayouts = &p.set_layout_;
  plci.pushConstantRangeCount = desc.push_constant_bytes ? 1 : 0;
  plci.pPushConstantRanges = &range;
  FX_RETURN_IF_ERROR(check(vkCreatePipelineLayout(p.device_, &plci, nullptr, &p.layout_),
                           "vkCreatePipelineLayout").with_context(ctx));

  // The shader module is only needed while the pipeline is built.
  VkShaderModuleCreateInfo sci{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  sci.codeSize = desc.spirv.size_bytes();
  sci.pCode = desc.spirv.data();
  VkShaderModule module;
  FX_RETURN_IF_ERROR(check(vkCreateShaderModule(p.device_, &sci, nullptr, &module), "vkCreateShaderModule")
                         .with_context(ctx));
  struct FreeModule {
    VkDevice d; VkShaderModule m;
    ~FreeModule() { vkDestroyShaderModule(d, m, nullptr); }
  } free_module{p.device_, module};

  std::vector<VkSpecializationMapEntry> entries(desc.specialization.size());
  for (uint32_t i = 0; i < entries.size(); ++i) entries[i] = {i, i * 4u, 4u};
  VkSpecializationInfo spec{static_cast<uint32_t>(entries.size()), entries.data(),
                            desc.specialization.size() * 4, desc.specialization.data()};
  VkComputePipelineCreateInfo ci{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  ci.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  ci.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  ci.stage.module = module;
  ci.stage.pName = "main";
  ci.stage.pSpecializationInfo = entries.empty() ? nullptr : &spec;
  ci.layout = p.layout_;
  FX_RETURN_IF_ERROR(check(vkCreateComputePipelines(p.device_, VK_NULL_HANDLE, 1, &ci, nullptr, &p.pipeline_),
                           "vkCreateComputePipelines").with_context(ctx));
  return p;
}

ComputePipeline::ComputePipeline(ComputePipeline&& o) noexcept { *this = std::move(o); }

ComputePipeline& ComputePipeline::operator=(ComputePipeline&& o) noexcept {
  if (this != &o) {
    this->~ComputePipeline();
    device_ = std::exchange(o.device_, VK_NULL_HANDLE);
    set_layout_ = std::exchange(o.set_layout_, VK_NULL_HANDLE);
    layout_ = std::exchange(o.layout_, VK_NULL_HANDLE);
    pipeline_ = std::exchange(o.pipeline_, VK_NULL_HANDLE);
    num_buffers_ = o.num_buffers_;
    push_bytes_ = o.push_bytes_;
    name_ = std::move(o.name_);
  }
  return *this;
}

ComputePipeline::~ComputePipeline() {
  if (device_ == VK_NULL_HANDLE) return;
  if (pipeline_) vkDestroyPipeline(device_, pipeline_, nullptr);
  if (layout_) vkDestroyPipelineLayout(device_, layout_, nullptr);
  if (set_layout_) vkDestroyDescriptorSetLayout(device_, set_layout_, nullptr);
  device_ = VK_NULL_HANDLE;
}

// -------------------------------------------------------------------------------- TimestampPool
Result<TimestampPool> TimestampPool::create(const Device& device, uint32_t count) {
  if (device.info().timestamp_valid_bits == 0)
    return error("device '" + device.info().name + "' has no timestamps on its compute queue");
  TimestampPool t;
  t.device_ = device.handle();
  t.count_ = count;
  t.period_ns_ = device.info().timestamp_period_ns;
  uint32_t bits = device.info().timestamp_valid_bits;
  t.mask_ = bits >= 64 ? ~0ull : ((1ull << bits) - 1);
  VkQueryPoolCreateInfo ci{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
  ci.queryType = VK_QUERY_TYPE_TIMESTAMP;
  ci.queryCount = count;
  VK_RETURN_IF_ERROR(vkCreateQueryPool(t.device_, &ci, nullptr, &t.pool_));
  return t;
}

TimestampPool::TimestampPool(TimestampPool&& o) noexcept { *this = std::move(o); }

TimestampPool& TimestampPool::operator=(TimestampPool&& o) noexcept {
  if (this != &o) {
    this->~TimestampPool();
    device_ = std::exchange(o.device_, VK_NULL_HANDLE);
    pool_ = std::exchange(o.pool_, VK_NULL_HANDLE);
    count_ = o.count_;
    period_ns_ = o.period_ns_;
    mask_ = o.mask_;
  }
  return *this;
}

TimestampPool::~TimestampPool() {
  if (device_ && pool_) vkDestroyQueryPool(device_, pool_, nullptr);
  device_ = VK_NULL_HANDLE;
  pool_ = VK_NULL_HANDLE;
}

Result<std::vector<double>> TimestampPool::read_intervals_ms() const {
  std::vector<uint64_t> ticks(count_);
  VK_RETURN_IF_ERROR(vkGetQueryPoolResults(device_, pool_, 0, count_, ticks.size() * 8, ticks.data(), 8,
                                           VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
  std::vector<double> ms;
  for (uint32_t i = 1; i < count_; ++i)
    ms.push_back(static_cast<double>((ticks[i] - ticks[i - 1]) & mask_) * period_ns_ * 1e-6);
  return ms;
}

// ------------------------------------------------------------------------------------- Commands
Result<Commands> Commands::create(const Device& device) {
  Commands c;
  c.device_ = &device;
  VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pci.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pci.queueFamilyIndex = device.queue_family();
  VK_RETURN_IF_ERROR(vkCreateCommandPool(device.handle(), &pci, nullptr, &c.pool_));
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = c.pool_;
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  VK_RETURN_IF_ERROR(vkAllocateCommandBuffers(device.handle(), &ai, &c.cb_));
  VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  VK_RETURN_IF_ERROR(vkCreateFence(device.handle(), &fci, nullptr, &c.fence_));
  return c;
}

Commands::Commands(Commands&& o) noexcept { *this = std::move(o); }

Commands& Commands::operator=(Commands&& o) noexcept {
  if (this != &o) {
    this->~Commands();
    device_ = std::exchange(o.device_, nullptr);
    pool_ = std::exchange(o.pool_, VK_NULL_HANDLE);
    cb_ = std::exchange(o.cb_, VK_NULL_HANDLE);
    fence_ = std::exchange(o.fence_, VK_NULL_HANDLE);
    descriptor_pools_ = std::move(o.descriptor_pools_);
    o.descriptor_pools_.clear();
    current_pool_ = o.current_pool_;
    recording_ = o.recording_;
  }
  return *this;
}

Commands::~Commands() {
  if (!device_) return;
  VkDevice d = device_->handle();
  if (fence_) vkDestroyFence(d, fence_, nullptr);
  for (auto p : descriptor_pools_) vkDestroyDescriptorPool(d, p, nullptr);
  if (pool_) vkDestroyCommandPool(d, pool_, nullptr);  // frees cb_
  descriptor_pools_.clear();
  device_ = nullptr;
}

Status Commands::begin() {
  VkDevice d = device_->handle();
  for (auto p : descriptor_pools_) VK_RETURN_IF_ERROR(vkResetDescriptorPool(d, p, 0));
  current_pool_ = 0;
  VK_RETURN_IF_ERROR(vkResetCommandBuffer(cb_, 0));
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  VK_RETURN_IF_ERROR(vkBeginCommandBuffer(cb_, &bi));
  recording_ = true;
  return ok_status();
}

Result<VkDescriptorSet> Commands::allocate_set(VkDescriptorSetLayout layout) {
  constexpr uint32_t kSetsPerPool = 64, kBuffersPerPool = 64 * 16;
  VkDevice d = device_->handle();
  for (;;) {
    if (current_pool_ == descriptor_pools_.size()) {
      VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, kBuffersPerPool};
      VkDescriptorPoolCreateInfo ci{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
      ci.maxSets = kSetsPerPool;
      ci.poolSizeCount = 1;
      ci.pPoolSizes = &size;
      VkDescriptorPool pool;
      VK_RETURN_IF_ERROR(vkCreateDescriptorPool(d, &ci, nullptr, &pool));
      descriptor_pools_.push_back(pool);
    }
    VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    ai.descriptorPool = descriptor_pools_[current_pool_];
    ai.descriptorSetCount = 1;
    ai.pSetLayouts = &layout;
    VkDescriptorSet set;
    VkResult r = vkAllocateDescriptorSets(d, &ai, &set);
    if (r == VK_SUCCESS) return set;
    if (r != VK_ERROR_OUT_OF_POOL_MEMORY && r != VK_ERROR_FRAGMENTED_POOL)
      return check(r, "vkAllocateDescriptorSets");
    ++current_pool_;  // this pool is full: move on to the next (or a new) one
  }
}

void Commands::barrier() {
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT |
                     VK_ACCESS_TRANSFER_WRITE_BIT;
  vkCmdPipelineBarrier(cb_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                       VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1, &mb, 0, nullptr, 0,
                       nullptr);
}

Status Commands::dispatch(const ComputePipeline& pipeline, std::initializer_list<const Buffer*> buffers,
                          const void* push, size_t push_bytes, uint32_t gx, uint32_t gy, uint32_t gz) {
  const std::string ctx = "dispatch of '" + pipeline.name() + "'";
  if (!recording_) return error(ctx + ": begin() was not called");
  if (buffers.size() != pipeline.num_buffers())
    return error(ctx + ": " + std::to_string(buffers.size()) + " buffers given, the kernel binds " +
                 std::to_string(pipeline.num_buffers()));
  if (push_bytes != pipeline.push_constant_bytes())
    return error(ctx + ": " + std::to_string(push_bytes) + " push-constant bytes given, the kernel takes " +
                 std::to_string(pipeline.push_constant_bytes()));
  const uint32_t max_groups = device_->info().max_workgroup_count_x;
  if (gx > max_groups) return error(ctx + ": " + std::to_string(gx) + " workgroups exceed the device limit " +
                                    std::to_string(max_groups));
  if (gx == 0 || gy == 0 || gz == 0) return ok_status();  // nothing to do (empty input)

  FX_ASSIGN_OR_RETURN(VkDescriptorSet set, allocate_set(pipeline.set_layout()));
  std::vector<VkDescriptorBufferInfo> infos;
  infos.reserve(buffers.size());
  for (const Buffer* b : buffers) infos.push_back({b->handle(), 0, VK_WHOLE_SIZE});
  std::vector<VkWriteDescriptorSet> writes(buffers.size());
  for (uint32_t i = 0; i < writes.size(); ++i) {
    writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    writes[i].dstSet = set;
    writes[i].dstBinding = i;
    writes[i].descriptorCount = 1;
    writes[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    writes[i].pBufferInfo = &infos[i];
  }
  vkUpdateDescriptorSets(device_->handle(), static_cast<uint32_t>(writes.size()), writes.data(), 0, nullptr);
  vkCmdBindPipeline(cb_, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.handle());
  vkCmdBindDescriptorSets(cb_, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.layout(), 0, 1, &set, 0, nullptr);
  if (push_bytes)
    vkCmdPushConstants(cb_, pipeline.layout(), VK_SHADER_STAGE_COMPUTE_BIT, 0, static_cast<uint32_t>(push_bytes), push);
  vkCmdDispatch(cb_, gx, gy, gz);
  barrier();
  return ok_status();
}

void Commands::copy(const Buffer& src, Buffer& dst, VkDeviceSize bytes) {
  VkBufferCopy region{0, 0, bytes};
  vkCmdCopyBuffer(cb_, src.handle(), dst.handle(), 1, &region);
  barrier();
}

void Commands::fill(Buffer& dst, uint32_t value) {
  vkCmdFillBuffer(cb_, dst.handle(), 0, VK_WHOLE_SIZE, value);
  barrier();
}

void Commands::reset_timestamps(const TimestampPool& pool) { vkCmdResetQueryPool(cb_, pool.handle(), 0, pool.count()); }

void Commands::timestamp(const TimestampPool& pool, uint32_t query) {
  vkCmdWriteTimestamp(cb_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, pool.handle(), query);
}

Status Commands::submit_and_wait() {
  if (!recording_) return error("submit without begin()");
  recording_ = false;
  VK_RETURN_IF_ERROR(vkEndCommandBuffer(cb_));
  VkDevice d = device_->handle();
  VK_RETURN_IF_ERROR(vkResetFences(d, 1, &fence_));
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cb_;
  VK_RETURN_IF_ERROR(vkQueueSubmit(device_->queue(), 1, &si, fence_));
  VK_RETURN_IF_ERROR(vkWaitForFences(d, 1, &fence_, VK_TRUE, UINT64_MAX));
  return ok_status();
}

}  // namespace facexfer::vk
