#include "host/mesh/adjacency.h"

#include <algorithm>

namespace facexfer {

Csr vertex_faces(const MatrixX3i& F, int64_t num_vertices) {
  Csr csr;
  csr.offsets.assign(num_vertices + 1, 0);
  auto corner_is_first = [&](Eigen::Index t, int c) {  // skip a vertex repeated in one triangle
    for (int k = 0; k < c; ++k)
      if (F(t, k) == F(t, c)) return false;
    return true;
  };
  for (Eigen::Index t = 0; t < F.rows(); ++t)
    for (int c = 0; c < 3; ++c)
      if (corner_is_first(t, c)) ++csr.offsets[F(t, c) + 1];
  for (int64_t v = 0; v < num_vertices; ++v) csr.offsets[v + 1] += csr.offsets[v];
  csr.items.resize(csr.offsets.back());
  std::vector<int32_t> fill(csr.offsets.begin(), csr.offsets.end() - 1);
  for (Eigen::Index t = 0; t < F.rows(); ++t)  // increasing t, so each list comes out sorted
    for (int c = 0; c < 3; ++c)
      if (corner_is_first(t, c)) csr.items[fill[F(t, c)]++] = static_cast<int32_t>(t);
  return csr;
}

Csr vertex_neighbors(const MatrixX3i& F, int64_t num_vertices) {
  std::vector<std::vector<int32_t>> lists(num_vertices);
  for (Eigen::Index t = 0; t < F.rows(); ++t)
    for (int c = 0; c < 3; ++c) {
      int32_t a = F(t, c), b = F(t, (c + 1) % 3);
      if (a == b) continue;
      lists[a].push_back(b);
      lists[b].push_back(a);
    }
  Csr csr;
  csr.offsets.assign(num_vertices + 1, 0);
  for (int64_t v = 0; v < num_vertices; ++v) {
    auto& l = lists[v];
    std::sort(l.begin(), l.end());
    l.erase(std::unique(l.begin(), l.end()), l.end());
    csr.offsets[v + 1] = csr.offsets[v] + static_cast<int32_t>(l.size());
  }
  csr.items.reserve(csr.offsets.back());
  for (auto& l : lists) csr.items.insert(csr.items.end(), l.begin(), l.end());
  return csr;
}

}  // namespace facexfer
