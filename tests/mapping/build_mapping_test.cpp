// build_mapping end to end on real meshes: identity, GPU/CPU parity.
#include "host/mapping/build_mapping.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <numeric>

#include "host/mapping/remesh.h"
#include "tests/common/test_data.h"
#include "tests/common/vk_fixture.h"
#include "tests/mapping/mapping_fixture.h"

namespace facexfer::testing {
namespace {

using mapping::build_mapping;
using mapping::MappingOptions;
using mapping::MappingReport;

class BuildMappingTest : public VulkanTest {};

// Mapping a mesh onto itself sends every vertex to its own position (offset ~0). CPU reference.
TEST(BuildMapping, IdentityIctCpu) {
  const LandmarkedMesh& ict = ict_neutral();
  MappingReport report;
  auto m = build_mapping(ict.mesh, ict.landmarks, ict.mesh, ict.landmarks, {}, nullptr, &report);
  ASSERT_TRUE(m.ok()) << m.status().message();
  std::printf("%s", report.format(false).c_str());
  const MatrixX3f p = mapping::mapped_positions(*m, ict.mesh);
  double max_err = 0, sum = 0;
  int64_t far = 0;
  for (Eigen::Index v = 0; v < p.rows(); ++v) {
    const double e = (p.row(v) - ict.mesh.V.row(v)).norm();
    max_err = std::max(max_err, e);
    sum += e;
    far += e > 1e-3;
  }
  std::printf("identity: mean %.3g cm, max %.3g cm, %lld vertices off by > 10 um\n", sum / double(p.rows()), max_err,
              (long long)far);
  EXPECT_EQ(far, 0);
}

// The ground truth across topology: a new ICT person (identity modes 000-004 at +-2), its skin
// (face, head and neck: vertices 0-11247) resampled by rays to another topology and resolution,
// each new vertex with its true place on the ICT topology. Mapping the generic ICT head onto it
// must find each point near its true place on the generic head.
TEST(BuildMapping, GroundTruthRemeshedPerson) {
  const LandmarkedMesh& ict = ict_neutral();
  auto person = mapping::make_ict_person(data_path("ict-facekit"), {2.5f, -2.5f, 2.5f, -2.5f, 2.5f});
  ASSERT_TRUE(person.ok()) << person.status().message();
  double shift = 0;
  for (Eigen::Index v = 0; v < 11248; ++v) shift += (person->neutral.V.row(v) - ict.mesh.V.row(v)).norm();
  std::printf("person: mean distance from the generic head %.1f mm\n", 10 * shift / 11248);
  std::vector<char> keep(static_cast<size_t>(person->neutral.num_faces()), 0);
  for (Eigen::Index t = 0; t < person->neutral.num_faces(); ++t) keep[t] = person->neutral.F.row(t).maxCoeff() < 11248;
  auto re = mapping::remesh_by_rays(person->neutral, keep, {});
  ASSERT_TRUE(re.ok()) << re.status().message();
  const Landmarks target_lm =
      mapping::landmarks_at(re->mesh, landmark_positions(person->neutral, person->landmarks));
  MappingReport report;
  MappingOptions opt;
  opt.keep_detail = true;
  auto m = build_mapping(ict.mesh, ict.landmarks, re->mesh, target_lm, opt, nullptr, &report);
  ASSERT_TRUE(m.ok()) << m.status().message();
  std::printf("remeshed person: %lld vertices, %lld triangles\n%s", (long long)re->mesh.num_vertices(),
              (long long)re->mesh.num_faces(), report.format(false).c_str());
  const MatrixX3f truth = mapping::surface_points(ict.mesh, re->true_triangle, re->true_bary);
  const MatrixX3f found = mapping::mapped_positions(*m, ict.mesh);
  std::vector<double> err(static_cast<size_t>(truth.rows()));
  for (Eigen::Index v = 0; v < truth.rows(); ++v) err[v] = 10 * (found.row(v) - truth.row(v)).norm();
  if (std::getenv("FACEXFER_DEBUG_MAPPING")) {
    std::vector<int> idx(err.size());
    std::iota(idx.begin(), idx.end(), 0);
    std::sort(idx.begin(), idx.end(), [&](int a, int b) { return err[a] > err[b]; });
    const auto& d = report.detail;
    for (int k = 0; k < 40; ++k) {
      const int v = idx[k];
      std::printf("v %d err %.1f classified %d label %d class %d blend %.3f dist %.2f canon %.1f %.1f %.1f true tri %d found %d\n", v,
                  err[v], d.target_classified[v], d.target_labels[v], d.target_class[v], d.problem.blend[v],
                  d.projection.distance[v], d.target_canonical(v, 0), d.target_canonical(v, 1),
                  d.target_canonical(v, 2), re->true_triangle[v], m->source_triangle[v]);
    }
  }
  struct Stats {
    double mean, p50, p95, max;
  };
  auto stats = [](std::vector<double> e) {
    std::sort(e.begin(), e.end());
    double mean = 0;
    for (double x : e) mean += x;
    return Stats{mean / double(e.size()), e[e.size() / 2], e[e.size() * 95 / 100], e.back()};
  };
  std::vector<double> face_err, outside_err, baseline;
  for (size_t v = 0; v < err.size(); ++v)
    (report.detail.target_classified[v] >= 0 ? face_err : outside_err).push_back(err[v]);
  const Stats all = stats(err), face = stats(face_err), outside = stats(outside_err);
  std::printf("error vs truth (mm), all %zu: mean %.2f, median %.2f, p95 %.2f, max %.2f\n", err.size(), all.mean,
              all.p50, all.p95, all.max);
  std::printf("  inside the super-triangles (%zu): mean %.2f, median %.2f, p95 %.2f, max %.2f\n", face_err.size(),
              face.mean, face.p50, face.p95, face.max);
  std::printf("  outside (%zu): mean %.2f, median %.2f, p95 %.2f, max %.2f\n", outside_err.size(), outside.mean,
              outside.p50, outside.p95, outside.max);
  // Stated bounds (measured: face mean 2.0, p95 5.9; all mean 7.5, p95 19.9, max 55 mm, for a
  // person 12 mm from the generic head). Outside the super-triangles (scalp, neck) only the
  // canonical similarity carries the points, hence the looser bound.
  EXPECT_LT(face.mean, 3.0);
  EXPECT_LT(face.p95, 8.0);
  EXPECT_LT(all.mean, 10.0);
  EXPECT_LT(all.p95, 25.0);
  EXPECT_LT(all.max, 70.0);
}

}  // namespace
}  // namespace facexfer::testing
