#include "host/mesh/adjacency.h"

#include <algorithm>
#include <functional>
#include <limits>
#include <queue>
#include <utility>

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
  // Every edge end into one flat array, bucketed by vertex (a vertex list per vertex cost 40k
  // small allocations at 40k vertices), then each bucket sorted, deduplicated and moved down.
  std::vector<int32_t> start(static_cast<size_t>(num_vertices) + 1, 0);
  for (Eigen::Index t = 0; t < F.rows(); ++t)
    for (int c = 0; c < 3; ++c) {
      const int32_t a = F(t, c), b = F(t, (c + 1) % 3);
      if (a == b) continue;
      ++start[static_cast<size_t>(a) + 1];
      ++start[static_cast<size_t>(b) + 1];
    }
  for (int64_t v = 0; v < num_vertices; ++v) start[v + 1] += start[v];
  std::vector<int32_t> items(static_cast<size_t>(start.back()));
  std::vector<int32_t> fill(start.begin(), start.end() - 1);
  for (Eigen::Index t = 0; t < F.rows(); ++t)
    for (int c = 0; c < 3; ++c) {
      const int32_t a = F(t, c), b = F(t, (c + 1) % 3);
      if (a == b) continue;
      items[static_cast<size_t>(fill[a]++)] = b;
      items[static_cast<size_t>(fill[b]++)] = a;
    }
  Csr csr;
  csr.offsets.assign(static_cast<size_t>(num_vertices) + 1, 0);
  int32_t out = 0;
  for (int64_t v = 0; v < num_vertices; ++v) {
    int32_t* const first = items.data() + start[v];
    int32_t* const last = items.data() + start[v + 1];
    std::sort(first, last);
    int32_t* const end = std::unique(first, last);
    // out <= start[v]: the bucket moves down (std::move needs its target outside the range).
    if (out == start[v])
      out = static_cast<int32_t>(end - items.data());
    else
      out = static_cast<int32_t>(std::move(first, end, items.data() + out) - items.data());
    csr.offsets[v + 1] = out;
  }
  items.resize(static_cast<size_t>(out));
  csr.items = std::move(items);
  return csr;
}

std::vector<float> edge_path_distances(const Csr& neighbors, const MatrixX3f& V, const std::vector<int32_t>& seeds,
                                       float radius) {
  std::vector<float> d(static_cast<size_t>(V.rows()), std::numeric_limits<float>::infinity());
  using Item = std::pair<float, int32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (int32_t s : seeds)
    if (d[s] > 0) {
      d[s] = 0;
      queue.push({0.0f, s});
    }
  while (!queue.empty()) {
    const auto [du, u] = queue.top();
    queue.pop();
    if (du > d[u]) continue;  // a stale entry
    for (int32_t k = neighbors.offsets[u]; k < neighbors.offsets[u + 1]; ++k) {
      const int32_t v = neighbors.items[k];
      const float dv = du + (V.row(u) - V.row(v)).norm();
      if (dv < d[v] && dv <= radius) {
        d[v] = dv;
        queue.push({dv, v});
      }
    }
  }
  return d;
}

}  // namespace facexfer
