// project: Ericson's closest point, the tie rule, normal agreement, and GPU == CPU.
#include "cpu_reference/project.h"

#include <gtest/gtest.h>

#include <cmath>

#include "kernels/project.h"
#include "tests/common/vk_fixture.h"

namespace facexfer::testing {
namespace {

TEST(ClosestPoint, EveryVoronoiRegion) {
  const Eigen::Vector3f a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  Eigen::Vector3f bary;
  struct Case {
    Eigen::Vector3f p, foot, bary;
  };
  const Case cases[] = {
      {{0.25f, 0.25f, 2}, {0.25f, 0.25f, 0}, {0.5f, 0.25f, 0.25f}},  // face
      {{-1, -1, 0}, {0, 0, 0}, {1, 0, 0}},                           // vertex a
      {{2, -0.5f, 1}, {1, 0, 0}, {0, 1, 0}},                         // vertex b
      {{-0.5f, 3, 0}, {0, 1, 0}, {0, 0, 1}},                         // vertex c
      {{0.5f, -1, 0}, {0.5f, 0, 0}, {0.5f, 0.5f, 0}},                // edge ab
      {{-1, 0.5f, 0}, {0, 0.5f, 0}, {0.5f, 0, 0.5f}},                // edge ac
      {{1, 1, 0}, {0.5f, 0.5f, 0}, {0, 0.5f, 0.5f}},                 // edge bc
  };
  for (const Case& k : cases) {
    const Eigen::Vector3f foot = ref::closest_point_on_triangle(k.p, a, b, c, &bary);
    EXPECT_LT((foot - k.foot).norm(), 1e-6) << k.p.transpose();
    EXPECT_LT((bary - k.bary).norm(), 1e-6) << k.p.transpose();
  }
}

// Two unit triangles in z = 0 sharing the edge x = 1 (T0 left, T1 right), and T2 above them at
// z = 1 facing down. Identity maps, one list holding all three.
ref::ProjectProblem two_triangles_and_a_roof() {
  ref::ProjectProblem pr;
  pr.source_V.resize(7, 3);
  pr.source_V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 2, 0, 0, 0, 0, 1, 1, 1, 1, 1, 0, 1;
  pr.source_F.resize(3, 3);
  pr.source_F << 0, 1, 2, 1, 3, 2, 4, 5, 6;  // T2 = (4, 5, 6) is clockwise from above: faces -z
  pr.source_normals = ref::triangle_cross_normals(pr.source_V, pr.source_F);
  pr.maps.assign(ref::kProjectMapStride, 0.0f);
  for (int i = 0; i < 3; ++i) {
    pr.maps[4 * i + i] = 1;
    pr.maps[12 + 3 * i + i] = 1;
  }
  pr.candidates.offsets = {0, 3};
  pr.candidates.items = {0, 1, 2};
  pr.cos2 = 0.25f;
  pr.detour_factor2 = 4;
  pr.detour_add2 = 0;
  pr.tie_tolerance = 1e-10f;
  return pr;
}

void add_point(ref::ProjectProblem& pr, const Eigen::Vector3f& p, const Eigen::Vector3f& n) {
  const Eigen::Index i = pr.points.rows();
  pr.points.conservativeResize(i + 1, 3);
  pr.normals.conservativeResize(i + 1, 3);
  pr.points.row(i) = p.transpose();
  pr.normals.row(i) = n.transpose();
  pr.list.push_back(0);
  pr.near_map.push_back(0);
  pr.far_map.push_back(0);
  pr.blend.push_back(1);
}

TEST(Project, TieRuleAndNormalAgreement) {
  ref::ProjectProblem pr = two_triangles_and_a_roof();
  const Eigen::Vector3f up(0, 0, 1), down(0, 0, -1);
  add_point(pr, {1, 0.25f, 0.25f}, up);   // on the shared edge's normal plane: T0 and T1 tie -> T0
  add_point(pr, {1, 0.5f, 0.6f}, up);     // nearer the roof, but it faces down: the floor (T0)
  add_point(pr, {1, 0.5f, 0.75f}, down);  // the same point facing down: the roof
  add_point(pr, {0.9f, 0.2f, 0.95f}, up); // the floor is > 2x farther than the roof: detour -> roof
  ref::ProjectResult r;
  ref::project(pr, r);
  EXPECT_EQ(r.triangle, (std::vector<int32_t>{0, 0, 2, 2}));
  EXPECT_NEAR(r.offset[0], 0.25f, 1e-6);
  EXPECT_NEAR(r.distance[1], 0.6f, 1e-6);
  EXPECT_NEAR(r.offset[2], 0.25f, 1e-6);  // below the roof, which faces -z: on its front side
  // The foot point reproduces from the barycentrics.
  const Eigen::Vector3f foot = r.bary(0, 0) * pr.source_V.row(0) + r.bary(0, 1) * pr.source_V.row(1) +
                               r.bary(0, 2) * pr.source_V.row(2);
  EXPECT_LT((foot - Eigen::Vector3f(1, 0.25f, 0)).norm(), 1e-6);
}

// A fan of `spokes` triangles around the origin in z = 0, listed in a shuffled id order, one list.
ref::ProjectProblem fan(int spokes) {
  ref::ProjectProblem pr = two_triangles_and_a_roof();
  pr.source_V.resize(spokes + 1, 3);
  pr.source_V.row(0).setZero();
  for (int k = 0; k < spokes; ++k) {
    const double a = 2 * 3.14159265358979 * k / spokes;
    pr.source_V.row(k + 1) << float(std::cos(a)), float(std::sin(a)), 0;
  }
  pr.source_F.resize(spokes, 3);
  for (int k = 0; k < spokes; ++k) pr.source_F.row(k) << 0, k + 1, (k + 1) % spokes + 1;
  pr.source_normals = ref::triangle_cross_normals(pr.source_V, pr.source_F);
  pr.candidates.offsets = {0, spokes};
  pr.candidates.items.clear();
  for (int k = 0; k < spokes; ++k) pr.candidates.items.push_back((k * 7 + 3) % spokes);  // 7 coprime to spokes
  return pr;
}

// The tie rule holds however many candidates tie: above the hub of a fan every triangle is at
// the same distance, more of them than project keeps in its tie set (16) for 24 spokes, so that
// case takes the second scan. The lowest id wins, with either loops.
TEST(Project, TiesBeyondTheTieSetTakeTheLowestId) {
  for (int spokes : {6, 16, 17, 24}) {
    ref::ProjectProblem pr = fan(spokes);
    add_point(pr, {0, 0, 0.5f}, {0, 0, 1});      // above the hub: all tie
    add_point(pr, {0, 0, -0.5f}, {0, 0, 1});     // below it, facing up: all tie too
    add_point(pr, {0.3f, 0.01f, 0.2f}, {0, 0, 1});  // inside triangle 0
    for (ref::ProjectLoops loops : {ref::ProjectLoops::kFastest, ref::ProjectLoops::kPlain}) {
      ref::ProjectResult r;
      ref::project(pr, r, loops);
      EXPECT_EQ(r.triangle, (std::vector<int32_t>{0, 0, 0})) << spokes << " spokes";
      EXPECT_NEAR(r.distance[0], 0.5f, 1e-6);
      EXPECT_NEAR(r.bary(0, 0), 1.0f, 1e-6);  // the hub
    }
  }
}

class ProjectGpuTest : public VulkanTest {};

TEST_F(ProjectGpuTest, HandMadeCasesMatchCpu) {
  ref::ProjectProblem pr = two_triangles_and_a_roof();
  for (int i = 0; i <= 20; ++i)
    for (int j = 0; j <= 20; ++j) {
      const Eigen::Vector3f p(-0.5f + i * 0.15f, -0.5f + j * 0.1f, (i + j) % 7 * 0.2f - 0.3f);
      add_point(pr, p, (i % 2) ? Eigen::Vector3f(0, 0, 1) : Eigen::Vector3f(0.3f, 0.1f, -1));
    }
  ref::ProjectResult c, g;
  ref::project(pr, c);
  Status st = kernels::project(device(), pr, g);
  ASSERT_TRUE(st.ok()) << st.message();
  EXPECT_EQ(c.triangle, g.triangle);
  double max_err = 0;
  for (size_t i = 0; i < c.triangle.size(); ++i) {
    max_err = std::max(max_err, double((c.bary.row(i) - g.bary.row(i)).cwiseAbs().maxCoeff()));
    max_err = std::max(max_err, double(std::abs(c.offset[i] - g.offset[i])));
  }
  std::printf("hand-made: %zu points, max |GPU - CPU| %.3g\n", c.triangle.size(), max_err);
  EXPECT_LT(max_err, 1e-5);
}

}  // namespace
}  // namespace facexfer::testing
