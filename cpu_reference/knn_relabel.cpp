#include "cpu_reference/knn_relabel.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace facexfer::ref {

namespace {

// Pass semantics for one unlabelled vertex v, from `in`: its new label or -1.
int32_t relabel_one(const std::vector<int32_t>& in, const Csr& neighbors, int32_t k, int32_t v) {
  const int32_t begin = neighbors.offsets[v], end = neighbors.offsets[v + 1];
  const int32_t degree = end - begin;
  if (degree == 0) return -1;
  int32_t labelled = 0;
  for (int32_t e = begin; e < end; ++e) labelled += in[neighbors.items[e]] >= 0 ? 1 : 0;
  if (labelled < std::min(k, degree)) return -1;
  // Majority by counting, for each labelled neighbour, how many share its label: O(degree^2),
  // no scratch memory, the same loop as the shader.
  int32_t best = -1, best_count = 0;
  for (int32_t e = begin; e < end; ++e) {
    const int32_t l = in[neighbors.items[e]];
    if (l < 0) continue;
    int32_t count = 0;
    for (int32_t f = begin; f < end; ++f) count += in[neighbors.items[f]] == l ? 1 : 0;
    if (count > best_count || (count == best_count && l < best)) {
      best = l;
      best_count = count;
    }
  }
  return best;
}

}  // namespace

int64_t knn_relabel_pass(const std::vector<int32_t>& in, std::vector<int32_t>& out, const Csr& neighbors, int32_t k) {
  const auto n = static_cast<int32_t>(in.size());
  out.resize(in.size());
  int64_t changed = 0;
  for (int32_t v = 0; v < n; ++v) {
    out[v] = in[v];
    if (in[v] >= 0) continue;
    out[v] = relabel_one(in, neighbors, k, v);
    changed += out[v] >= 0 ? 1 : 0;
  }
  return changed;
}

int64_t label_by_nearest(std::vector<int32_t>& labels, const MatrixX3f& V) {
  const auto n = static_cast<int32_t>(labels.size());
  std::vector<int32_t> labelled;
  for (int32_t v = 0; v < n; ++v)
    if (labels[v] >= 0) labelled.push_back(v);
  if (labelled.empty() || static_cast<int32_t>(labelled.size()) == n) return 0;
  // A uniform grid over the labelled vertices, searched in growing shells of cells.
  Eigen::Vector3f lo = V.row(labelled[0]), hi = lo;
  for (int32_t v : labelled) {
    lo = lo.cwiseMin(V.row(v).transpose());
    hi = hi.cwiseMax(V.row(v).transpose());
  }
  const float extent = std::max((hi - lo).maxCoeff(), 1e-12f);
  const int res = std::clamp(static_cast<int>(std::cbrt(static_cast<double>(labelled.size()))), 1, 128);
  const float cell = extent / static_cast<float>(res) * 1.0001f;
  auto cell_of = [&](const Eigen::Vector3f& p, int axis) {
    return std::clamp(static_cast<int>(std::floor((p(axis) - lo(axis)) / cell)), 0, res - 1);
  };
  std::vector<std::vector<int32_t>> grid(static_cast<size_t>(res) * res * res);
  auto index = [&](int x, int y, int z) { return (static_cast<size_t>(z) * res + y) * res + x; };
  for (int32_t v : labelled) {
    const Eigen::Vector3f p = V.row(v);
    grid[index(cell_of(p, 0), cell_of(p, 1), cell_of(p, 2))].push_back(v);
  }
  std::vector<int32_t> result = labels;
  int64_t count = 0;
  for (int32_t v = 0; v < n; ++v) {
    if (labels[v] >= 0) continue;
    const Eigen::Vector3f p = V.row(v);
    // Distance from p to the grid box (p may lie outside it), in cells: shells before it are empty.
    const int cx = cell_of(p, 0), cy = cell_of(p, 1), cz = cell_of(p, 2);
    float best = std::numeric_limits<float>::infinity();
    int32_t best_v = -1;
    auto visit = [&](int x, int y, int z) {
      for (int32_t u : grid[index(x, y, z)]) {
        const float d = (V.row(u) - V.row(v)).squaredNorm();
        if (d < best || (d == best && u < best_v)) {  // ties: the lowest id, whatever the visit order
          best = d;
          best_v = u;
        }
      }
    };
    for (int r = 0; r < res; ++r) {
      // The cells at Chebyshev distance r from p's cell: whole rows where y or z is on the
      // shell, else only its two x ends (walking the full cube and skipping the inside made a
      // far point cost O(r^4) cells: 0.9 s for a head split into 8,839 pieces).
      for (int z = std::max(cz - r, 0); z <= std::min(cz + r, res - 1); ++z)
        for (int y = std::max(cy - r, 0); y <= std::min(cy + r, res - 1); ++y) {
          if (std::abs(z - cz) == r || std::abs(y - cy) == r) {
            for (int x = std::max(cx - r, 0); x <= std::min(cx + r, res - 1); ++x) visit(x, y, z);
          } else {
            if (cx - r >= 0) visit(cx - r, y, z);
            if (r > 0 && cx + r <= res - 1) visit(cx + r, y, z);
          }
        }
      // A lower bound on the distance from p to any cell not visited yet: such a cell lies past
      // the visited cube on some axis, on a side where the grid goes on. (The bound r * cell -
      // distance to the box was loose for points far outside the labelled box, such as a
      // scalp behind a face, which then walked nearly every shell.)
      float beyond = std::numeric_limits<float>::infinity();
      const int c[3] = {cx, cy, cz};
      for (int a = 0; a < 3; ++a) {
        if (c[a] + r < res - 1) beyond = std::min(beyond, lo(a) + static_cast<float>(c[a] + r + 1) * cell - p(a));
        if (c[a] - r > 0) beyond = std::min(beyond, p(a) - (lo(a) + static_cast<float>(c[a] - r) * cell));
      }
      if (best_v >= 0 && (std::isinf(beyond) || (beyond > 0 && beyond * beyond >= best))) break;
    }
    result[v] = labels[best_v];
    ++count;
  }
  labels = std::move(result);
  return count;
}

KnnRelabelStats knn_relabel(std::vector<int32_t>& labels, const Csr& neighbors, const MatrixX3f& V, int32_t k) {
  // The passes of knn_relabel_pass, run on a frontier: a vertex that a pass leaves unlabelled
  // can only change in a later pass once one of its neighbours got a label, so each pass after
  // the first looks only at the unlabelled neighbours of the vertices the previous pass
  // labelled. Every decision reads the labels before the pass (Jacobi), as there: the same
  // labels and pass count, in O(#V) work instead of O(#V x passes) (a scalp far from the face
  // takes hundreds of passes on a 1M-vertex head).
  KnnRelabelStats stats;
  const auto n = static_cast<int32_t>(labels.size());
  std::vector<int32_t> frontier, next;
  for (int32_t v = 0; v < n; ++v)
    if (labels[v] < 0) frontier.push_back(v);
  std::vector<std::pair<int32_t, int32_t>> got;  // (vertex, label) of this pass
  std::vector<int32_t> stamp(labels.size(), -1);
  while (true) {
    got.clear();
    for (int32_t v : frontier) {
      const int32_t l = relabel_one(labels, neighbors, k, v);
      if (l >= 0) got.emplace_back(v, l);
    }
    ++stats.passes;
    if (got.empty()) break;
    stats.by_neighbors += static_cast<int64_t>(got.size());
    for (const auto& [v, l] : got) labels[v] = l;
    next.clear();
    for (const auto& [v, l] : got)
      for (int32_t e = neighbors.offsets[v]; e < neighbors.offsets[v + 1]; ++e) {
        const int32_t u = neighbors.items[e];
        if (labels[u] >= 0 || stamp[u] == stats.passes) continue;
        stamp[u] = stats.passes;
        next.push_back(u);
      }
    frontier.swap(next);
  }
  stats.by_nearest = label_by_nearest(labels, V);
  return stats;
}

}  // namespace facexfer::ref
