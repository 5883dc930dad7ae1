// Rigid parts (host/transfer/rigid_parts.h): which source parts move as one, which target parts
// follow them, and that on the Jeeliz boy the teeth rows stop tearing in jawOpen.
#include "host/transfer/rigid_parts.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <vector>
#include <utility>
#include <string>

#include "host/mesh/adjacency.h"
#include "host/transfer/quality.h"
#include "host/transfer/transfer_rig.h"
#include "tests/common/test_data.h"
#include "tests/transfer/assets.h"
#include "tests/transfer/test_mappings.h"

namespace facexfer {
namespace {

// `parts` separate two-triangle squares (unit, in the z = 0 plane, 2 apart along x).
Mesh squares(int parts) {
  Mesh m;
  m.V.resize(4 * parts, 3);
  m.F.resize(2 * parts, 3);
  for (int p = 0; p < parts; ++p) {
    const float x = 2.0f * float(p);
    m.V.row(4 * p + 0) << x, 0, 0;
    m.V.row(4 * p + 1) << x + 1, 0, 0;
    m.V.row(4 * p + 2) << x + 1, 1, 0;
    m.V.row(4 * p + 3) << x, 1, 0;
    m.F.row(2 * p) << 4 * p, 4 * p + 1, 4 * p + 2;
    m.F.row(2 * p + 1) << 4 * p, 4 * p + 2, 4 * p + 3;
  }
  return m;
}

// The largest distance between D's motion of `idx` and the best rigid motion of them.
double rigid_misfit(const MatrixX3f& X, const MatrixX3f& D, const std::vector<int32_t>& idx) {
  Eigen::Matrix3Xd a(3, Eigen::Index(idx.size())), b(3, Eigen::Index(idx.size()));
  for (size_t i = 0; i < idx.size(); ++i) {
    a.col(Eigen::Index(i)) = X.row(idx[i]).transpose().cast<double>();
    b.col(Eigen::Index(i)) = (X.row(idx[i]) + D.row(idx[i])).transpose().cast<double>();
  }
  const Eigen::Matrix4d u = Eigen::umeyama(a, b, false);
  return ((u.topLeftCorner<3, 3>() * a).colwise() + u.topRightCorner<3, 1>() - b).colwise().norm().maxCoeff();
}

// `shapes` of ICT FaceKit onto `target` with rigid parts (first) and, through the same mapping,
// without (second).
std::pair<Result<transfer::TransferResult>, Result<transfer::TransferResult>> with_and_without(
    const Rig& ict, const Rig& target, const std::vector<std::string>& shapes) {
  transfer::TransferOptions on;
  on.shapes = shapes;
  transfer::TransferOptions off = on;
  off.rigid_parts = false;
  auto a = transfer::transfer_rig(ict, target, on, nullptr);
  if (!a.ok()) return {std::move(a), error("not run")};
  auto b = transfer::transfer_rig(ict, target, off, nullptr, &a->mapping);
  return {std::move(a), std::move(b)};
}

TEST(RigidParts, APartTornBetweenTwoRigidGroupsFollowsTheOneItLandsOnMost) {
  // Source: squares A and B stand still, C turns about its own corner (rigid), D stretches.
  const Mesh source = squares(4);
  MatrixX3f d = MatrixX3f::Zero(16, 3);
  const Eigen::AngleAxisf turn(0.3f, Eigen::Vector3f::UnitZ());
  for (int v = 8; v < 12; ++v) {
    const Eigen::Vector3f x = source.V.row(v).transpose() - source.V.row(8).transpose();
    d.row(v) = (turn * x - x).transpose();
  }
  for (int v = 12; v < 16; ++v) d(v, 0) = 0.5f * (source.V(v, 0) - 6.0f);
  // Target: three squares. T0 lands 3 corners on A and 1 on C (torn between two groups): it
  // follows A and B's group, which stands still. T1 lands 2 and 2 on B and C: a tie, left alone
  // (no face beside it to decide).
  // T2 lands wholly on C: it moves with C already and is left alone.
  const Mesh target = squares(3);
  const Mapping m = testing::vertex_mapping(source, {0, 1, 2, 10, 4, 5, 9, 10, 8, 9, 10, 11});
  // A second shape that moves nothing changes nothing: every part is rigid in it.
  const MatrixX3f none_moves = MatrixX3f::Zero(16, 3);
  auto parts = transfer::find_rigid_parts(source, Landmarks{}, {d, none_moves}, target, Landmarks{}, m);
  ASSERT_TRUE(parts.ok()) << parts.status().message();
  ASSERT_EQ(parts->parts.size(), 1u);
  EXPECT_EQ(parts->parts[0].vertices, (std::vector<int32_t>{0, 1, 2, 3}));
  EXPECT_EQ(parts->parts[0].anchors, (std::vector<int32_t>{0, 1, 2}));

  // A shape carried vertex by vertex tears T0 (its fourth corner takes C's turn); the rigid
  // parts put it back still, and leave the others as they were.
  MatrixX3f carried(12, 3);
  for (int v = 0; v < 12; ++v) {
    const int32_t t = m.source_triangle[size_t(v)];
    int k = 0;
    while (m.bary(v, k) != 1.0f) ++k;
    carried.row(v) = d.row(source.F(t, k));
  }
  ASSERT_GT(carried.row(3).norm(), 0.1f);
  std::vector<MatrixX3f> fields{carried};
  transfer::apply_rigid_parts(*parts, target.V, fields);
  for (int v = 0; v < 4; ++v) EXPECT_TRUE(fields[0].row(v).isZero(0)) << "vertex " << v;
  for (int v = 4; v < 12; ++v) EXPECT_EQ(fields[0].row(v), carried.row(v)) << "vertex " << v;

  // What the quality report counts as reached: T0's fourth corner lands on C but carries A's
  // stillness, so with the rigid parts C is reached by nothing.
  const Mapping only = testing::vertex_mapping(source, {0, 1, 2, 10, 4, 5, 6, 7, 0, 1, 2, 3});
  auto one = transfer::find_rigid_parts(source, Landmarks{}, {d}, target, Landmarks{}, only);
  ASSERT_TRUE(one.ok());
  ASSERT_EQ(one->parts.size(), 1u);
  const std::vector<uint8_t> all = transfer::reached_source_vertices(only, source);
  const std::vector<uint8_t> kept = transfer::reached_source_vertices(only, source, &*one);
  EXPECT_EQ(all[10], 1);
  for (int v = 8; v < 12; ++v) EXPECT_EQ(kept[size_t(v)], 0) << "vertex " << v;
  for (int v = 0; v < 8; ++v) EXPECT_EQ(kept[size_t(v)], 1) << "vertex " << v;

  // D stretches: it is no group, and a part landing on it stays as it is.
  const Mapping soft = testing::vertex_mapping(source, {12, 13, 14, 15, 4, 5, 6, 7, 8, 9, 10, 11});
  auto none = transfer::find_rigid_parts(source, Landmarks{}, {d}, target, Landmarks{}, soft);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
}

TEST(RigidParts, TheJeelizBoysTeethRowsMoveRigidlyAndStopTearingInJawOpen) {
  const Rig& ict = testing::shared_rig("ict-facekit");
  const Rig boy = testing::rig_with_sidecar("jeeliz-boy", "jeeliz-boy.landmarks.json");
  ASSERT_FALSE(boy.landmarks.empty());
  const std::vector<std::string> shapes = {"jawOpen", "jawLeft"};
  auto [a, b] = with_and_without(ict, boy, shapes);
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_TRUE(b->rigid.empty());
  ASSERT_FALSE(a->rigid.empty());
  size_t vertices = 0;
  for (const auto& p : a->rigid.parts) vertices += p.vertices.size();
  std::printf("Jeeliz boy: %zu rigid parts, %zu vertices\n", a->rigid.parts.size(), vertices);
  for (size_t s = 0; s < shapes.size(); ++s) {
    const MatrixX3f& d = a->rig.deltas[s];
    const double largest = d.rowwise().norm().maxCoeff();
    for (const auto& p : a->rigid.parts) EXPECT_LT(rigid_misfit(boy.neutral.V, d, p.vertices), 1e-4 * largest);
    const int64_t with = a->quality[s].flipped_triangles, without = b->quality[s].flipped_triangles;
    std::printf("%s: %lld triangles flipped with rigid parts, %lld without (source: %lld)\n", shapes[s].c_str(),
                (long long)with, (long long)without, (long long)a->quality[s].source_flipped);
    // Measured: jawOpen 331 -> 71 (source 54), jawLeft 105 -> 21 (source 39).
    EXPECT_LT(with, without / 2) << shapes[s];
  }
  // The upper teeth row lands mostly on ICT FaceKit's upper teeth, which jawOpen leaves still:
  // some rigid part of over 500 vertices stands exactly still in jawOpen, and two open with the
  // jaw: the lower row, on the lower teeth, and the mouth floor (513 vertices), which lands on ICT
  // FaceKit's gums where they turn with the jaw (the second count). (The tongue lands wholly
  // there and so moves with the jaw already.)
  bool still = false;
  int opens = 0;
  const MatrixX3f& jaw = a->rig.deltas[0];
  const double largest = jaw.rowwise().norm().maxCoeff();
  for (const auto& p : a->rigid.parts) {
    if (p.vertices.size() < 500) continue;
    double m = 0;
    for (int32_t v : p.vertices) m = std::max(m, double(jaw.row(v).norm()));
    still = still || m == 0;
    opens += m > 0.5 * largest ? 1 : 0;
  }
  EXPECT_TRUE(still);
  EXPECT_EQ(opens, 2);
}

TEST(RigidParts, TheJeelizFoxsLowerTeethTurnWithTheJawAsTheFaceAroundThemDoes) {
  // Its lower teeth land 190 / 176 on ICT FaceKit's still and turning teeth: a near tie, which
  // the skin beside them decides (it moves with the jaw). Its artist's morph6 turns them too.
  const Rig& ict = testing::shared_rig("ict-facekit");
  const Rig fox = testing::rig_with_sidecar("jeeliz-fox", "jeeliz-fox.landmarks.json");
  ASSERT_FALSE(fox.landmarks.empty());
  auto [a, b] = with_and_without(ict, fox, {"jawOpen"});
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok()) << b.status().message();
  const MatrixX3f& jaw = a->rig.deltas[0];
  const double largest = jaw.rowwise().norm().maxCoeff();
  int still = 0, opens = 0;
  for (const auto& p : a->rigid.parts) {
    if (p.vertices.size() < 300) continue;  // the teeth rows: 376 and 367 vertices
    EXPECT_LT(rigid_misfit(fox.neutral.V, jaw, p.vertices), 1e-4 * largest);
    double m = 0;
    for (int32_t v : p.vertices) m = std::max(m, double(jaw.row(v).norm()));
    still += m == 0 ? 1 : 0;
    opens += m > 0.5 * largest ? 1 : 0;
  }
  EXPECT_EQ(still, 1);
  EXPECT_EQ(opens, 1);
  std::printf("Jeeliz fox jawOpen: %lld triangles flipped with rigid parts, %lld without (source: %lld)\n",
              (long long)a->quality[0].flipped_triangles, (long long)b->quality[0].flipped_triangles,
              (long long)a->quality[0].source_flipped);
  EXPECT_LT(a->quality[0].flipped_triangles, b->quality[0].flipped_triangles / 2);  // measured 7 and 408
}

TEST(RigidParts, OntoItsOwnNeutralTheRigComesBackWithinATenthOfAMillimetre) {
  // ICT FaceKit's teeth land on themselves: nothing tears, and what the rigid parts change is the
  // lower teeth's own departure from rigidity (up to 0.13 mm in jawOpen) on the parts that land
  // partly on a neighbouring tooth.
  const Rig& ict = testing::shared_rig("ict-facekit");
  transfer::TransferOptions on;
  on.shapes = {"jawOpen"};
  auto a = transfer::transfer_rig(ict, ict, on, nullptr);
  ASSERT_TRUE(a.ok()) << a.status().message();
  const auto at = std::find(ict.names.begin(), ict.names.end(), "jawOpen");
  ASSERT_NE(at, ict.names.end());
  const MatrixX3f diff = a->rig.deltas[0] - ict.deltas[size_t(at - ict.names.begin())];
  const double worst = diff.rowwise().norm().maxCoeff();
  std::printf("ICT FaceKit onto itself, jawOpen: largest difference %.4g cm\n", worst);
  EXPECT_LT(worst, 0.01);  // cm: a tenth of a millimetre (measured 0.0053)
}

}  // namespace
}  // namespace facexfer
