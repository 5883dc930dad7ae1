#include "kernels/tv_smooth.h"

#include <algorithm>
#include <utility>

#include "shaders/tv_smooth.spv.h"

namespace facexfer::kernels {

namespace {
struct Push {
  uint32_t num_vertices;
  uint32_t num_groups;  // padded fields / lanes
};
constexpr uint32_t kBuffers = 8;
constexpr uint32_t kMaxGroupsX = 65535;  // the smallest maxComputeWorkGroupCount[0] Vulkan allows

// Fields per invocation (shaders/tv_smooth.comp's LANES): 4 from 4 fields up, else 1.
uint32_t lanes_for(uint32_t num_fields) { return num_fields >= 4 ? 4u : 1u; }
// The field count the shader sees: padded to a multiple of the lanes with zero fields.
uint32_t padded(uint32_t num_fields) {
  const uint32_t l = lanes_for(num_fields);
  return (num_fields + l - 1) / l * l;
}

// Invocations per vertex (the shader's #G, its push constant num_groups).
uint32_t num_groups(uint32_t num_fields) { return padded(num_fields) / lanes_for(num_fields); }
// Which of a smoother's pipeline pairs serves this many fields: [0] one lane, [1] four.
size_t slot(uint32_t num_fields) { return lanes_for(num_fields) == 4 ? 1 : 0; }

// The 2D group counts covering #V * #G invocations (shaders/tv_smooth.comp flattens them).
std::pair<uint32_t, uint32_t> groups_for(uint32_t num_vertices, uint32_t num_fields, uint32_t local_size) {
  const uint64_t groups = (uint64_t{num_vertices} * num_groups(num_fields) + local_size - 1) / local_size;
  const auto gx = static_cast<uint32_t>(std::min<uint64_t>(groups, kMaxGroupsX));
  return {gx, static_cast<uint32_t>((groups + gx - 1) / gx)};
}
}  // namespace

Result<TvSmoother> TvSmoother::create(const vk::Device& device, const Mesh& mesh, const std::vector<int32_t>& fixed,
                                      const ref::TvSmoothOptions& options) {
  FX_RETURN_IF_ERROR(ref::validate_tv_options(options));
  TvSmoother t;
  t.device_ = &device;
  t.options_ = options;
  t.num_vertices_ = static_cast<uint32_t>(mesh.num_vertices());
  std::vector<int32_t> flags(mesh.num_vertices(), 0);
  for (int32_t v : fixed) {
    if (v < 0 || v >= mesh.num_vertices())
      return error("smoothing: fixed vertex " + std::to_string(v) + " outside the mesh's " +
                   std::to_string(mesh.num_vertices()) + " vertices");
    flags[v] = 1;
  }
  t.nbrs_ = ref::tv_neighbours(mesh.F, mesh.num_vertices(), options);
  FX_ASSIGN_OR_RETURN(t.commands_, vk::Commands::create(device));
  FX_ASSIGN_OR_RETURN(t.offsets_, device.create_buffer_from(std::span<const int32_t>(t.nbrs_.offsets)));
  FX_ASSIGN_OR_RETURN(t.items_, device.create_buffer_from(std::span<const int32_t>(t.nbrs_.items)));
  FX_ASSIGN_OR_RETURN(t.weights_, device.create_buffer_from(std::span<const float>(t.nbrs_.weights)));
  FX_ASSIGN_OR_RETURN(t.fixed_, device.create_buffer_from(std::span<const int32_t>(flags)));
  return t;
}

Status TvSmoother::set_fields(const std::vector<MatrixX3f>& d0) {
  const uint64_t nv = num_vertices_;
  for (size_t s = 0; s < d0.size(); ++s)
    if (static_cast<uint64_t>(d0[s].rows()) != nv)
      return error("smoothing: field " + std::to_string(s) + " has " + std::to_string(d0[s].rows()) +
                   " rows, the mesh " + std::to_string(nv) + " vertices");
  const uint32_t ns = static_cast<uint32_t>(d0.size());
  const uint64_t ns4 = padded(ns);
  const uint64_t bytes = ns4 * nv * 3 * sizeof(float);
  const uint64_t range = device_->info().max_storage_buffer_range;
  if (range != 0 && bytes > range)
    return error("smoothing: " + std::to_string(d0.size()) + " fields of " + std::to_string(nv) + " vertices need " +
                 std::to_string(bytes) + " bytes in one buffer, more than the device allows (" + std::to_string(range) +
                 "); smooth them in smaller batches");
  if (nv * 3 * ns4 > 0xffffffffu)
    return error("smoothing: " + std::to_string(d0.size()) + " fields of " + std::to_string(nv) +
                 " vertices are more than 2^32 floats, beyond the shader's indices; smooth them in smaller batches");
  // The pipelines of this many lanes, on first use (each compiled once per smoother); both or
  // neither: a failed creation leaves none behind.
  const size_t k = slot(ns);
  if (!iterate_[k] || !energy_[k]) {
    const uint32_t lanes = lanes_for(ns);
    const std::string suffix = lanes == 4 ? "" : "_1";
    FX_ASSIGN_OR_RETURN(vk::ComputePipeline it, vk::ComputePipeline::create(*device_, {"tv_smooth_iterate" + suffix,
                                                spirv::tv_smooth, kBuffers, sizeof(Push), {kLocalSize, 0, lanes}}));
    FX_ASSIGN_OR_RETURN(vk::ComputePipeline en, vk::ComputePipeline::create(*device_, {"tv_smooth_energy" + suffix,
                                                spirv::tv_smooth, kBuffers, sizeof(Push), {kLocalSize, 1, lanes}}));
    iterate_[k] = std::move(it);
    energy_[k] = std::move(en);
  }
  num_fields_ = static_cast<uint32_t>(d0.size());
  // Padding: zero fields, whose parameters (lambda 0, eps 1: ref::tv_field_params, field by
  // field) keep them zero.
  std::vector<MatrixX3f> all = d0;
  all.resize(ns4, MatrixX3f::Zero(static_cast<Eigen::Index>(nv), 3));
  const std::vector<ref::TvFieldParams> all_params = ref::tv_field_params(all, options_);
  params_.assign(all_params.begin(), all_params.begin() + static_cast<std::ptrdiff_t>(d0.size()));
  const std::vector<float> packed = ref::pack_fields(all);
  std::vector<float> params(2 * ns4);  // lambdas, then eps
  for (size_t s = 0; s < ns4; ++s) {
    params[s] = all_params[s].lambda;
    params[ns4 + s] = all_params[s].eps;
  }
  FX_ASSIGN_OR_RETURN(params_buf_, device_->create_buffer_from(std::span<const float>(params)));
  FX_ASSIGN_OR_RETURN(d0_, device_->create_buffer_from(std::span<const float>(packed)));
  FX_ASSIGN_OR_RETURN(da_, device_->create_buffer_from(std::span<const float>(packed)));
  FX_ASSIGN_OR_RETURN(db_, device_->create_buffer(bytes));
  FX_ASSIGN_OR_RETURN(terms_, device_->create_buffer(ns4 * nv * sizeof(float)));
  current_is_a_ = true;
  return ok_status();
}

Status TvSmoother::run(int iterations) {
  if (iterations <= 0 || num_fields_ == 0 || num_vertices_ == 0) return ok_status();
  FX_RETURN_IF_ERROR(commands_->begin());
  const auto [gx, gy] = groups_for(num_vertices_, num_fields_, kLocalSize);
  for (int k = 0; k < iterations; ++k) {
    const vk::Buffer* in = current_is_a_ ? &da_ : &db_;
    vk::Buffer* out = current_is_a_ ? &db_ : &da_;
    FX_RETURN_IF_ERROR(commands_->dispatch(*iterate_[slot(num_fields_)],
                                           {&offsets_, &items_, &weights_, &fixed_, &params_buf_, &d0_, in, out},
                                           Push{num_vertices_, num_groups(num_fields_)}, gx, gy));
    current_is_a_ = !current_is_a_;
  }
  return commands_->submit_and_wait();
}

Result<std::vector<double>> TvSmoother::energy() {
  std::vector<double> e(num_fields_, 0.0);
  if (num_fields_ == 0 || num_vertices_ == 0) return e;
  FX_RETURN_IF_ERROR(commands_->begin());
  const auto [gx, gy] = groups_for(num_vertices_, num_fields_, kLocalSize);
  FX_RETURN_IF_ERROR(commands_->dispatch(*energy_[slot(num_fields_)],
                                         {&offsets_, &items_, &weights_, &fixed_, &params_buf_, &d0_, &current(), &terms_},
                                         Push{num_vertices_, num_groups(num_fields_)}, gx, gy));
  FX_RETURN_IF_ERROR(commands_->submit_and_wait());
  const size_t ns4 = padded(num_fields_);
  std::vector<float> terms(ns4 * num_vertices_);
  FX_RETURN_IF_ERROR(device_->read_into(terms_, std::span<float>(terms)));
  // In vertex order per field, as ref::tv_energy_packed sums them.
  for (uint32_t i = 0; i < num_vertices_; ++i)
    for (uint32_t s = 0; s < num_fields_; ++s) e[s] += terms[static_cast<size_t>(i) * ns4 + s];
  return e;
}

Result<std::vector<MatrixX3f>> TvSmoother::fields() const {
  const size_t ns4 = padded(num_fields_);
  std::vector<float> packed(ns4 * num_vertices_ * 3);
  if (!packed.empty()) FX_RETURN_IF_ERROR(device_->read_into(current(), std::span<float>(packed)));
  std::vector<MatrixX3f> all = ref::unpack_fields(packed, num_vertices_, ns4);
  all.resize(num_fields_);  // the padding off
  return all;
}

Result<std::vector<MatrixX3f>> tv_smooth(const vk::Device& device, const Mesh& mesh, const std::vector<int32_t>& fixed,
                                         const std::vector<MatrixX3f>& d0, const ref::TvSmoothOptions& options) {
  FX_ASSIGN_OR_RETURN(TvSmoother s, TvSmoother::create(device, mesh, fixed, options));
  FX_RETURN_IF_ERROR(s.set_fields(d0));
  FX_RETURN_IF_ERROR(s.run(options.iterations));
  return s.fields();
}

}  // namespace facexfer::kernels
