#include "cpu_reference/vertex_normals.h"

#include "host/mesh/adjacency.h"

namespace facexfer::ref {

MatrixX3f vertex_normals(const MatrixX3f& V, const MatrixX3i& F) {
  const Csr inc = vertex_faces(F, V.rows());
  MatrixX3f N(V.rows(), 3);
  for (Eigen::Index v = 0; v < V.rows(); ++v) {
    Eigen::Vector3f n = Eigen::Vector3f::Zero();
    for (int32_t k = inc.offsets[v]; k < inc.offsets[v + 1]; ++k) {
      const int32_t t = inc.items[k];
      const Eigen::Vector3f a = V.row(F(t, 0)), b = V.row(F(t, 1)), c = V.row(F(t, 2));
      n += (b - a).cross(c - a);
    }
    const float len = n.norm();
    N.row(v) = len > 0 ? Eigen::Vector3f(n / len) : Eigen::Vector3f::Zero();
  }
  return N;
}

}  // namespace facexfer::ref
