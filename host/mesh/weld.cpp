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

Weld weld_coincident(const Mesh& mesh, const std::function<bool(int32_t, int32_t)>& may_weld) {
  const auto nv = static_cast<int32_t>(mesh.num_vertices());
  std::vector<int32_t> rep(static_cast<size_t>(nv));
  for (int32_t v = 0; v < nv; ++v) rep[size_t(v)] = v;
  if (nv > 0) {
    // The grid of welded_components (mesh.cpp), so that what it counts as one part is welded.
    const Bounds b = bounds(mesh.V);
    const double cell = std::max(kSeamWeldTolerance * double((b.max - b.min).norm()), 1e-30);
    std::vector<std::pair<std::array<int64_t, 3>, int32_t>> keys(static_cast<size_t>(nv));
    for (int32_t v = 0; v < nv; ++v) {
      std::array<int64_t, 3> k;
      for (int c = 0; c < 3; ++c) k[size_t(c)] = std::llround(double(mesh.V(v, c) - b.min(c)) / cell);
      keys[size_t(v)] = {k, v};
    }
    std::sort(keys.begin(), keys.end());  // a group's vertices in ascending order
    std::vector<int32_t> heads;           // the group's vertices that weld to no earlier one
    for (size_t i = 0; i < keys.size();) {
      size_t j = i + 1;
      while (j < keys.size() && keys[j].first == keys[i].first) ++j;
      heads.clear();
      for (size_t k = i; k < j; ++k) {
        const int32_t v = keys[k].second;
        auto h = std::find_if(heads.begin(), heads.end(), [&](int32_t a) { return !may_weld || may_weld(a, v); });
        if (h == heads.end()) {
          heads.push_back(v);
        } else {
          rep[size_t(v)] = *h;
        }
      }
      i = j;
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
