#include "cpu_reference/classify.h"

#include <algorithm>
#include <cassert>

#include "cpu_reference/parallel.h"

namespace facexfer::ref {

// Written as plain float operations one at a time; the project compiles in ISO C++ mode, where
// GCC does not contract a*b - c*d into a fused multiply-add, matching the shader's `precise`.
float edge_function(const MatrixX2f& corners, int32_t i, int32_t j, float px, float py) {
  const int32_t lo = std::min(i, j), hi = std::max(i, j);
  const float ax = corners(lo, 0), ay = corners(lo, 1);
  const float ex = corners(hi, 0) - ax;
  const float ey = corners(hi, 1) - ay;
  const float dy = py - ay;
  const float dx = px - ax;
  const float e1 = ex * dy;
  const float e2 = ey * dx;
  const float e = e1 - e2;
  return i < j ? e : -e;
}

void classify(const MatrixX3f& points, float min_z, const MatrixX2f& corners, const MatrixX3i& triangles,
              std::vector<int32_t>& label, MatrixX3f& bary) {
  const Eigen::Index n = points.rows();
  label.assign(static_cast<size_t>(n), -1);
  bary.setZero(n, 3);
  std::vector<float> sign(static_cast<size_t>(triangles.rows()));
  for (Eigen::Index t = 0; t < triangles.rows(); ++t) {
    const int32_t a = triangles(t, 0), b = triangles(t, 1), c = triangles(t, 2);
    assert(a >= 0 && b >= 0 && c >= 0 && a < corners.rows() && b < corners.rows() && c < corners.rows());
    const float area = edge_function(corners, a, b, corners(c, 0), corners(c, 1));
    sign[t] = area > 0 ? 1.0f : (area < 0 ? -1.0f : 0.0f);
  }
  // Each point on its own: the same labels on any number of threads.
  parallel_for(n, 1024, [&](int64_t first, int64_t last) {
    for (Eigen::Index p = first; p < last; ++p) {
      if (!(points(p, 2) >= min_z)) continue;
      const float px = points(p, 0), py = points(p, 1);
      for (Eigen::Index t = 0; t < triangles.rows(); ++t) {
        const float s = sign[t];
        if (s == 0) continue;
        const int32_t a = triangles(t, 0), b = triangles(t, 1), c = triangles(t, 2);
        const float e_bc = edge_function(corners, b, c, px, py);
        const float e_ca = edge_function(corners, c, a, px, py);
        const float e_ab = edge_function(corners, a, b, px, py);
        if (s * e_bc >= 0 && s * e_ca >= 0 && s * e_ab >= 0) {
          label[p] = static_cast<int32_t>(t);
          const float sum = e_bc + e_ca + e_ab;
          bary.row(p) << e_bc / sum, e_ca / sum, e_ab / sum;
          break;
        }
      }
    }
  });
}

}  // namespace facexfer::ref
