#include "host/mesh/weld.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace facexfer {

Mesh Weld::welded(const Mesh& mesh) const {
  Mesh out;
  out.V.resize(static_cast<Eigen::Index>(first.size()), 3);
  for (size_t w = 0; w < first.size(); ++w) out.V.row(Eigen::Index(w)) = mesh.V.row(first[w]);
  out.F.resize(mesh.F.rows(), 3);
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t)
    for (int k = 0; k < 3; ++k) out.F(t, k) = to_welded[size_t(mesh.F(t, k))];
  return out;
}

MatrixX3f Weld::restrict(const MatrixX3f& field) const {
  MatrixX3f out(static_cast<Eigen::Index>(first.size()), 3);
  for (size_t w = 0; w < first.size(); ++w) out.row(Eigen::Index(w)) = field.row(first[w]);
  return out;
}

MatrixX3f Weld::expand(const MatrixX3f& welded_field) const {
  MatrixX3f out(static_cast<Eigen::Index>(to_welded.size()), 3);
  for (size_t v = 0; v < to_welded.size(); ++v) out.row(Eigen::Index(v)) = welded_field.row(to_welded[v]);
  return out;
}

Csr coincident_runs(const Mesh& mesh, double tolerance) {
  const auto nv = static_cast<int32_t>(mesh.num_vertices());
  Csr runs;
  runs.offsets.push_back(0);
  if (nv == 0) return runs;
  const Bounds b = bounds(mesh.V);
  const double cell = std::max(tolerance * double((b.max - b.min).norm()), 1e-30);
  std::vector<std::pair<std::array<int64_t, 3>, int32_t>> keys(static_cast<size_t>(nv));
  for (int32_t v = 0; v < nv; ++v) {
    std::array<int64_t, 3> k;
    for (int c = 0; c < 3; ++c) k[size_t(c)] = std::llround(double(mesh.V(v, c) - b.min(c)) / cell);
    keys[size_t(v)] = {k, v};
  }
  std::sort(keys.begin(), keys.end());  // a run's vertices in ascending order
  runs.items.reserve(keys.size());
  for (size_t i = 0; i < keys.size(); ++i) {
    if (i > 0 && keys[i].first != keys[i - 1].first) runs.offsets.push_back(static_cast<int32_t>(i));
    runs.items.push_back(keys[i].second);
  }
  runs.offsets.push_back(nv);
  return runs;
}

Weld weld_coincident(const Mesh& mesh, const std::function<bool(int32_t, int32_t)>& may_weld) {
  const auto nv = static_cast<int32_t>(mesh.num_vertices());
  std::vector<int32_t> rep(static_cast<size_t>(nv));
  for (int32_t v = 0; v < nv; ++v) rep[size_t(v)] = v;
  const Csr runs = coincident_runs(mesh, kSeamWeldTolerance);
  std::vector<int32_t> heads;  // the run's vertices that weld to no earlier one
  for (size_t r = 0; r + 1 < runs.offsets.size(); ++r) {
    heads.clear();
    for (int32_t k = runs.offsets[r]; k < runs.offsets[r + 1]; ++k) {
      const int32_t v = runs.items[size_t(k)];
      auto h = std::find_if(heads.begin(), heads.end(), [&](int32_t a) { return !may_weld || may_weld(a, v); });
      if (h == heads.end()) {
        heads.push_back(v);
      } else {
        rep[size_t(v)] = *h;
      }
    }
  }
  Weld w;
  w.to_welded.resize(static_cast<size_t>(nv));
  for (int32_t v = 0; v < nv; ++v) {
    if (rep[size_t(v)] == v) {
      w.to_welded[size_t(v)] = static_cast<int32_t>(w.first.size());
      w.first.push_back(v);
    } else {
      w.to_welded[size_t(v)] = w.to_welded[size_t(rep[size_t(v)])];  // rep < v: numbered already
    }
  }
  return w;
}

}  // namespace facexfer
