#include <gtest/gtest.h>

#include "host/mesh/subdivide.h"

namespace facexfer {
namespace {

// One triangle (0, 1, 2) becomes four over the three edge midpoints 3 (0-1), 4 (1-2), 5 (2-0):
//        2
//       5  4
//     0   3   1
TEST(Subdivide, OneTriangleBecomesFourAtTheMidpoints) {
  Mesh m;
  m.V.resize(3, 3);
  m.V << 0, 0, 0, 2, 0, 0, 0, 2, 0;
  m.F.resize(1, 3);
  m.F << 0, 1, 2;
  std::vector<MatrixX3f> fields = {m.V * 2};
  Mesh s = subdivide_midpoint(m, &fields);
  ASSERT_EQ(s.num_vertices(), 6);
  ASSERT_EQ(s.num_faces(), 4);
  EXPECT_EQ(s.V.row(3), Eigen::RowVector3f(1, 0, 0));
  EXPECT_EQ(s.V.row(4), Eigen::RowVector3f(1, 1, 0));
  EXPECT_EQ(s.V.row(5), Eigen::RowVector3f(0, 1, 0));
  EXPECT_EQ(fields[0].row(4), Eigen::RowVector3f(2, 2, 0));
  for (Eigen::Index t = 0; t < 4; ++t) {  // all children keep the parent's orientation (+Z)
    Eigen::Vector3f a = s.V.row(s.F(t, 0)), b = s.V.row(s.F(t, 1)), c = s.V.row(s.F(t, 2));
    EXPECT_GT((b - a).cross(c - a).z(), 0.0f) << t;
  }
}

TEST(Subdivide, SharedEdgesGetOneMidpointAndLandmarksStayPut) {
  Rig rig;
  rig.neutral.V.resize(4, 3);
  rig.neutral.V << 0, 0, 0, 1, 0, 0, 1, 1, 0.5f, 0, 1, 0;
  rig.neutral.F.resize(2, 3);
  rig.neutral.F << 0, 1, 3, 1, 2, 3;
  rig.deltas = {MatrixX3f::Random(4, 3)};
  rig.names = {"a"};
  // Surface points in each child region of triangle 0, and a vertex point.
  std::vector<Eigen::Vector3f> bs = {{0.7f, 0.2f, 0.1f}, {0.1f, 0.8f, 0.1f}, {0.2f, 0.2f, 0.6f}, {0.3f, 0.3f, 0.4f}};
  for (auto b : bs) rig.landmarks.points.push_back({-1, 0, b});
  rig.landmarks.points.push_back({2, -1, Eigen::Vector3f::Zero()});
  MatrixX3f before = landmark_positions(rig.neutral, rig.landmarks);
  Rig s = subdivide_rig(rig, 2);
  EXPECT_EQ(s.neutral.num_faces(), 32);
  EXPECT_EQ(s.neutral.num_vertices(), 4 + 5 + 16);  // +edges at level 1 (5), then level 2 (16)
  MatrixX3f after = landmark_positions(s.neutral, s.landmarks);
  EXPECT_TRUE(after.isApprox(before, 1e-6f)) << before << "\n--\n" << after;
  for (const auto& p : s.landmarks.points)
    if (p.triangle >= 0) {
      EXPECT_GE(p.bary.minCoeff(), -1e-6f);
    }
  ASSERT_EQ(s.deltas[0].rows(), s.neutral.num_vertices());
}

}  // namespace
}  // namespace facexfer
