// CPU reference (the specification) of shaders/transfer.comp: displacements carried from the
// source onto the target through the mapping (DESIGN §4, the paper's Eq. 6-7).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "host/mesh/mesh.h"

namespace facexfer::ref {

using RowMatrix3f = Eigen::Matrix<float, 3, 3, Eigen::RowMajor>;

// The mapping in the flat form the kernel reads. Target vertex p takes the displacement
//   d_p = A_{region[p]} * sum_k weights(p, k) * delta[corners(p, k)]        (k = 0, 1, 2)
// A landmark target vertex is packed with its source landmark's corners and weights (a vertex
// landmark v as corners (v, v, v), weights (1, 0, 0)), so it takes that landmark's
// displacement through the same formula: host/transfer/transfer_map.h builds this form.
struct TransferMap {
  int64_t num_source_vertices = 0;
  MatrixX3i corners;               // #Vt x 3 source vertex ids, each in [0, num_source_vertices)
  MatrixX3f weights;               // #Vt x 3 barycentric weights (any real values; used as given)
  std::vector<int32_t> region;     // #Vt, each in [0, #R)
  std::vector<RowMatrix3f> maps;   // #R linear maps A_r, source mesh units -> target mesh units

  int64_t num_target_vertices() const { return corners.rows(); }
};

// Checks the sizes and index ranges above; `what` names the map in messages.
Status validate_transfer_map(const TransferMap& map, const std::string& what);

// For each source displacement field (#Vs x 3, Vs = map.num_source_vertices) the target field
// (#Vt x 3). Arithmetic in float, in the order s = w0*delta0 + w1*delta1 + w2*delta2 (left to
// right), then d = A * s row by row (a0*s.x + a1*s.y + a2*s.z), as the shader does.
// Precondition: validate_transfer_map(map) ok and every delta has num_source_vertices rows.
std::vector<MatrixX3f> transfer(const TransferMap& map, const std::vector<MatrixX3f>& deltas);

}  // namespace facexfer::ref
