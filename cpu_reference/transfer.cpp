#include "cpu_reference/transfer.h"

#include "cpu_reference/parallel.h"

#include <cassert>
#include <string>

namespace facexfer::ref {

Status validate_transfer_map(const TransferMap& map, const std::string& what) {
  const int64_t n = map.corners.rows();
  if (map.weights.rows() != n || static_cast<int64_t>(map.region.size()) != n)
    return error(what + ": corners (" + std::to_string(n) + "), weights (" + std::to_string(map.weights.rows()) +
                 ") and regions (" + std::to_string(map.region.size()) + ") differ in length");
  if (map.maps.empty() && n > 0) return error(what + ": no region maps");
  for (int64_t p = 0; p < n; ++p) {
    for (int k = 0; k < 3; ++k)
      if (map.corners(p, k) < 0 || map.corners(p, k) >= map.num_source_vertices)
        return error(what + ": target vertex " + std::to_string(p) + " refers to source vertex " +
                     std::to_string(map.corners(p, k)) + ", outside [0, " +
                     std::to_string(map.num_source_vertices) + ")");
    if (map.region[p] < 0 || map.region[p] >= static_cast<int32_t>(map.maps.size()))
      return error(what + ": target vertex " + std::to_string(p) + " has region " + std::to_string(map.region[p]) +
                   ", outside [0, " + std::to_string(map.maps.size()) + ")");
  }
  return ok_status();
}

std::vector<MatrixX3f> transfer(const TransferMap& map, const std::vector<MatrixX3f>& deltas) {
  const int64_t nt = map.num_target_vertices();
  std::vector<MatrixX3f> out(deltas.size());
  for (MatrixX3f& d : out) d.resize(nt, 3);
  // Blocks of target vertices, every field for each: a block's map entries are read once for all
  // fields instead of once per field. Each output element is written by one (field, vertex), with
  // the same float operations in any order, so the result does not depend on the blocking.
  parallel_for(nt, 512, [&](int64_t first, int64_t last) {
    for (size_t f = 0; f < deltas.size(); ++f) {
      const MatrixX3f& delta = deltas[f];
      assert(delta.rows() == map.num_source_vertices);
      MatrixX3f& d = out[f];
      for (int64_t p = first; p < last; ++p) {
        float s[3];
        for (int c = 0; c < 3; ++c) {
          s[c] = map.weights(p, 0) * delta(map.corners(p, 0), c);
          s[c] += map.weights(p, 1) * delta(map.corners(p, 1), c);
          s[c] += map.weights(p, 2) * delta(map.corners(p, 2), c);
        }
        const RowMatrix3f& A = map.maps[map.region[p]];
        for (int r = 0; r < 3; ++r) {
          float v = A(r, 0) * s[0];
          v += A(r, 1) * s[1];
          v += A(r, 2) * s[2];
          d(p, r) = v;
        }
      }
    }
  });
  return out;
}

}  // namespace facexfer::ref
