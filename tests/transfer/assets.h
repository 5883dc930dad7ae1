// The real rigs of ../shared/data, each loaded once per test process (geometry-central's
// asset fixture), and small helpers shared by the transfer tests.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <random>

#include "host/io/rig.h"
#include "tests/common/test_data.h"

namespace facexfer::testing {

// load_rig of data_path(relative), cached. Fails the test (and returns an empty rig) on error.
inline const Rig& shared_rig(const std::string& relative) {
  static std::map<std::string, std::unique_ptr<Rig>> cache;
  auto& slot = cache[relative];
  if (!slot) {
    auto r = io::load_rig(data_path(relative));
    EXPECT_TRUE(r.ok()) << relative << ": " << r.status().message();
    slot = std::make_unique<Rig>(r.ok() ? std::move(r).value() : Rig{});
  }
  return *slot;
}

// load_rig of data_path(relative) with the landmarks of tests/data/landmarks/<sidecar> (not
// cached). Fails the test (and returns an empty rig) on error.
inline Rig rig_with_sidecar(const std::string& relative, const std::string& sidecar) {
  io::LoadRigOptions lo;
  lo.landmarks = source_dir() / "tests/data/landmarks" / sidecar;
  auto r = io::load_rig(data_path(relative), lo);
  EXPECT_TRUE(r.ok()) << relative << ": " << r.status().message();
  return r.ok() ? std::move(r).value() : Rig{};
}

// A one-triangle rig with a morph target per name (target k lifts vertex k % 3 by 1 along z): for
// the files where only the shapes' names and an animation of their weights matter.
inline Rig tiny_rig(const std::vector<std::string>& names) {
  Rig rig;
  rig.neutral.V.resize(3, 3);
  rig.neutral.V << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  rig.neutral.F.resize(1, 3);
  rig.neutral.F << 0, 1, 2;
  rig.neutral.face_polygon = {0};
  rig.neutral.polygon_sizes = {3};
  rig.names = names;
  for (size_t k = 0; k < names.size(); ++k) {
    rig.deltas.push_back(MatrixX3f::Zero(3, 3));
    rig.deltas.back()(Eigen::Index(k % 3), 2) = 1;
  }
  return rig;
}

// A smooth synthetic displacement field on a mesh without blendshapes: a few sine waves over
// the positions, scaled to about 2 % of the bounding box, different per `seed`.
inline MatrixX3f synthetic_field(const Mesh& m, int seed) {
  const Bounds b = bounds(m.V);
  const float size = (b.max - b.min).norm();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1, 1);
  Eigen::Matrix3f K;
  for (int i = 0; i < 9; ++i) K.data()[i] = u(rng) * 6.0f / size;
  MatrixX3f d(m.num_vertices(), 3);
  for (int64_t v = 0; v < m.num_vertices(); ++v)
    for (int c = 0; c < 3; ++c) d(v, c) = 0.02f * size * std::sin(K.row(c).dot(m.V.row(v).transpose() - b.min));
  return d;
}

struct FieldError {
  double max = 0, mean = 0, scale = 0;  // max / mean |a_i - b_i| over entries; scale = max |b_i| (row norm)
};
inline FieldError field_error(const std::vector<MatrixX3f>& a, const std::vector<MatrixX3f>& b) {
  FieldError e;
  double sum = 0;
  int64_t n = 0;
  for (size_t s = 0; s < a.size(); ++s) {
    const MatrixX3f diff = (a[s] - b[s]).cwiseAbs();
    e.max = std::max<double>(e.max, diff.maxCoeff());
    sum += diff.cast<double>().sum();
    n += diff.size();
    e.scale = std::max<double>(e.scale, b[s].rowwise().norm().maxCoeff());
  }
  e.mean = n ? sum / n : 0;
  return e;
}

// `rig` written one piece per triangle, as a flat-shaded export writes it: a vertex keeps its id
// at its first use and every further use is a copy appended after the vertices (original[v]:
// the vertex a split vertex copies, itself for the first #V). Shapes and landmarks (vertex ids
// kept) follow.
inline Rig split_per_triangle(const Rig& rig, std::vector<int32_t>& original) {
  const auto n = rig.neutral.num_vertices();
  Rig split;
  split.landmarks = rig.landmarks;
  split.names = rig.names;
  split.neutral.F = rig.neutral.F;
  original.clear();
  std::vector<char> used(static_cast<size_t>(n), 0);
  for (int32_t v = 0; v < n; ++v) original.push_back(v);
  for (Eigen::Index t = 0; t < split.neutral.F.rows(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int32_t p = rig.neutral.F(t, k);
      if (!used[size_t(p)]) {
        used[size_t(p)] = 1;
        continue;
      }
      split.neutral.F(t, k) = static_cast<int32_t>(original.size());
      original.push_back(p);
    }
  auto gather = [&](const MatrixX3f& X) {
    MatrixX3f out(static_cast<Eigen::Index>(original.size()), 3);
    for (size_t v = 0; v < original.size(); ++v) out.row(Eigen::Index(v)) = X.row(original[v]);
    return out;
  };
  split.neutral.V = gather(rig.neutral.V);
  for (const MatrixX3f& d : rig.deltas) split.deltas.push_back(gather(d));
  return split;
}

}  // namespace facexfer::testing
