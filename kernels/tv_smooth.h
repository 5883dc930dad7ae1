// GPU face of shaders/tv_smooth.comp: the stateful TV smoother (geometry-central style).
// The energy, the iteration and its guarantee are specified in cpu_reference/tv_smooth.h;
// ref::TvSmoother is the CPU solver with this same interface.
//
//   auto s = TvSmoother::create(device, mesh, landmark_vertices, options);  // lists, buffers, pipelines
//   s->set_fields(d0);              // #S fields of #V x 3 (uploads; restarts from d0)
//   s->run(10); s->energy(); s->run(10); ...
//   auto d = s->fields();           // downloads
#pragma once

#include <optional>

#include "cpu_reference/tv_smooth.h"
#include "host/core/pipeline.h"

namespace facexfer::kernels {

class TvSmoother {
 public:
  static constexpr uint32_t kLocalSize = 64;

  // Builds the neighbour lists (ref::tv_neighbours) on the host, uploads them and the fixed
  // flags, and creates both pipelines. `fixed`: vertex ids held at their data, in [0, #V).
  static Result<TvSmoother> create(const vk::Device& device, const Mesh& mesh, const std::vector<int32_t>& fixed,
                                   const ref::TvSmoothOptions& options = {});
  TvSmoother(TvSmoother&&) noexcept = default;
  TvSmoother& operator=(TvSmoother&&) noexcept = default;

  // Uploads the data fields (each #V x 3) and restarts from them. All fields live on the device
  // at once (three copies; from 4 fields up their count #S is padded to #S4, a multiple of 4,
  // with zero fields for the shader's vec4 path): errors when #S4 * #V * 12 bytes exceed the
  // device's storage-buffer range (or #V * 3 * #S4 exceeds 2^32 floats); the caller then smooths
  // in batches (host/transfer does).
  Status set_fields(const std::vector<MatrixX3f>& d0);
  // `iterations` Jacobi steps in one submission.
  Status run(int iterations);
  // E(d) per field at the current iterate (per-vertex terms on the device, summed in double here).
  Result<std::vector<double>> energy();
  // The current iterate, #S fields of #V x 3.
  Result<std::vector<MatrixX3f>> fields() const;

  const ref::TvNeighbours& neighbours() const { return nbrs_; }
  const std::vector<ref::TvFieldParams>& params() const { return params_; }

 private:
  TvSmoother() = default;
  const vk::Buffer& current() const { return current_is_a_ ? da_ : db_; }

  const vk::Device* device_ = nullptr;
  ref::TvSmoothOptions options_;
  uint32_t num_vertices_ = 0;
  uint32_t num_fields_ = 0;
  ref::TvNeighbours nbrs_;
  std::vector<ref::TvFieldParams> params_;
  // Per lanes (shaders/tv_smooth.comp: [0] 1 field per invocation, [1] 4), made by the first
  // set_fields that needs them. commands_ is optional only because it has no empty state;
  // create() always sets it.
  std::optional<vk::ComputePipeline> iterate_[2], energy_[2];
  std::optional<vk::Commands> commands_;
  vk::Buffer offsets_, items_, weights_, fixed_, params_buf_, d0_, da_, db_, terms_;
  bool current_is_a_ = true;
};

// One shot: the smoothed fields after options.iterations steps (the contract of ref::TvSmoother).
Result<std::vector<MatrixX3f>> tv_smooth(const vk::Device& device, const Mesh& mesh, const std::vector<int32_t>& fixed,
                                         const std::vector<MatrixX3f>& d0, const ref::TvSmoothOptions& options = {});

}  // namespace facexfer::kernels
