// GPU face of shaders/transfer.comp (CPU reference and the map's contract:
// cpu_reference/transfer.h).
#pragma once

#include "cpu_reference/transfer.h"
#include "host/core/pipeline.h"

namespace facexfer::kernels {

class Transfer {
 public:
  static constexpr uint32_t kLocalSize = 64;
  static Result<Transfer> create(const vk::Device& device);

  // Buffers, tightly packed: corners #Vt*3 int32, weights #Vt*3 float, region #Vt int32,
  // maps #R*9 float (row-major), deltas num_shapes*#Vs*3 float, out num_shapes*#Vt*3 float.
  struct Buffers {
    const vk::Buffer* corners;
    const vk::Buffer* weights;
    const vk::Buffer* region;
    const vk::Buffer* maps;
    const vk::Buffer* deltas;
    vk::Buffer* out;
  };
  // One dispatch of (#Vt / local size) x num_shapes groups. num_shapes <= the device's
  // maxComputeWorkGroupCount[1] (65535 at least).
  Status record(vk::Commands& commands, const Buffers& buffers, uint32_t num_target, uint32_t num_source,
                uint32_t num_shapes) const;

 private:
  explicit Transfer(vk::ComputePipeline p) : pipeline_(std::move(p)) {}
  vk::ComputePipeline pipeline_;
};

// One shot with the contract of ref::transfer. The expressions go in batches as large as the
// device's storage-buffer range allows (all of them in one dispatch for any face-sized mesh);
// errors when a single expression does not fit.
Result<std::vector<MatrixX3f>> transfer(const vk::Device& device, const ref::TransferMap& map,
                                        const std::vector<MatrixX3f>& deltas);

}  // namespace facexfer::kernels
