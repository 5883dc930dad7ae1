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
  std::vector<int32_t> pts;  // the labelled vertices, reordered into a k-d tree's leaves
  for (int32_t v = 0; v < n; ++v)
    if (labels[v] >= 0) pts.push_back(v);
  if (pts.empty() || static_cast<int32_t>(pts.size()) == n) return 0;
  // A k-d tree (median splits on the widest axis, leaves of up to 8). A grid searched in
  // growing shells cost O(distance^3) cells for a point far from every labelled one (a scalp
  // behind a face, a mesh split into pieces that no edge joins): 0.9 s for 18k such points.
  struct Node {
    int32_t begin, end;        // its points: pts[begin, end)
    int32_t left = -1, right = -1;  // children; -1: a leaf
    int axis = 0;
    float split = 0;           // left's points have coordinate <= split on `axis`, right's >= it
  };
  std::vector<Node> nodes;
  nodes.reserve(2 * pts.size() / 4 + 2);
  auto build = [&](auto&& self, int32_t begin, int32_t end) -> int32_t {
    const auto id = static_cast<int32_t>(nodes.size());
    nodes.push_back(Node{begin, end});
    if (end - begin <= 8) return id;
    Eigen::Vector3f lo = V.row(pts[size_t(begin)]), hi = lo;
    for (int32_t i = begin; i < end; ++i) {
      lo = lo.cwiseMin(V.row(pts[size_t(i)]).transpose());
      hi = hi.cwiseMax(V.row(pts[size_t(i)]).transpose());
    }
    int axis = 0;
    (hi - lo).maxCoeff(&axis);
    const int32_t mid = begin + (end - begin) / 2;
    std::nth_element(pts.begin() + begin, pts.begin() + mid, pts.begin() + end,
                     [&](int32_t a, int32_t b) { return V(a, axis) < V(b, axis); });
    nodes[size_t(id)].axis = axis;
    nodes[size_t(id)].split = V(pts[size_t(mid)], axis);
    const int32_t left = self(self, begin, mid);
    const int32_t right = self(self, mid, end);
    nodes[size_t(id)].left = left;
    nodes[size_t(id)].right = right;
    return id;
  };
  build(build, 0, static_cast<int32_t>(pts.size()));

  std::vector<int32_t> result = labels;
  int64_t count = 0;
  std::vector<int32_t> stack;
  for (int32_t v = 0; v < n; ++v) {
    if (labels[v] >= 0) continue;
    const Eigen::Vector3f p = V.row(v);
    float best = std::numeric_limits<float>::infinity();
    int32_t best_v = -1;
    stack.assign(1, 0);
    while (!stack.empty()) {
      const Node& node = nodes[size_t(stack.back())];
      stack.pop_back();
      if (node.left < 0) {
        for (int32_t i = node.begin; i < node.end; ++i) {
          const int32_t u = pts[size_t(i)];
          const float d = (V.row(u) - V.row(v)).squaredNorm();
          if (d < best || (d == best && u < best_v)) {  // ties: the lowest id, whatever the visit order
            best = d;
            best_v = u;
          }
        }
        continue;
      }
      // The far side holds points at least |diff| away on the split axis; it is searched when
      // that could reach the best so far, ties included (equal distance, lower id).
      const float diff = p(node.axis) - node.split;
      const int32_t near_side = diff < 0 ? node.left : node.right, far_side = diff < 0 ? node.right : node.left;
      if (diff * diff <= best) stack.push_back(far_side);
      stack.push_back(near_side);  // popped first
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
