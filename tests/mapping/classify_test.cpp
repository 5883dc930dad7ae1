// classify: the edge-function test (Eq. 2), the tie rule, the depth gate, and GPU == CPU.
#include "cpu_reference/classify.h"

#include <gtest/gtest.h>

#include "host/mapping/canonical.h"
#include "host/mapping/face_template.h"
#include "kernels/classify.h"
#include "tests/common/vk_fixture.h"
#include "tests/mapping/mapping_fixture.h"

namespace facexfer::testing {
namespace {

//  3 ----- 2      corners of the unit square; T0 = (0, 1, 2), T1 = (0, 2, 3) share the
//  | T1  / |      diagonal 0-2. A point on the diagonal or at corner 0 / 2 is in both:
//  |   /   |      the lowest index (T0) takes it.
//  | / T0  |
//  0 ----- 1
struct Square {
  MatrixX2f corners{4, 2};
  MatrixX3i triangles{2, 3};
  Square() {
    corners << 0, 0, 1, 0, 1, 1, 0, 1;
    triangles << 0, 1, 2, 0, 2, 3;
  }
};

MatrixX3f points3(std::initializer_list<std::array<float, 2>> xy, float z = 0) {
  MatrixX3f p(static_cast<Eigen::Index>(xy.size()), 3);
  Eigen::Index i = 0;
  for (const auto& q : xy) p.row(i++) << q[0], q[1], z;
  return p;
}

TEST(Classify, TieRuleOnSharedEdgesAndVertices) {
  Square s;
  const MatrixX3f p = points3({{0.5f, 0.5f}, {0, 0}, {1, 1}, {0, 1}, {1, 0}, {0.75f, 0.25f}, {0.25f, 0.75f},
                               {0.5f, 0}, {0, 0.5f}, {2, 2}, {-0.001f, 0.5f}});
  std::vector<int32_t> label;
  MatrixX3f bary;
  ref::classify(p, -1, s.corners, s.triangles, label, bary);
  const std::vector<int32_t> want = {0, 0, 0, 1, 0, 0, 1, 0, 1, -1, -1};
  EXPECT_EQ(label, want);
  // Barycentrics: (0.75, 0.25) in T0 = (0,1,2) is 0.25*c0 + 0.5*c1 + 0.25*c2.
  EXPECT_FLOAT_EQ(bary(5, 0), 0.25f);
  EXPECT_FLOAT_EQ(bary(5, 1), 0.5f);
  EXPECT_FLOAT_EQ(bary(5, 2), 0.25f);
  EXPECT_EQ(bary.row(9), Eigen::RowVector3f::Zero());
  // The same with the triangles listed the other way round: the diagonal goes to the new T0.
  MatrixX3i swapped(2, 3);
  swapped << 0, 2, 3, 0, 1, 2;
  ref::classify(p, -1, s.corners, swapped, label, bary);
  EXPECT_EQ(label[0], 0);
  EXPECT_EQ(label[1], 0);
  EXPECT_EQ(label[4], 1);
}

// A clockwise triangle classifies the same as its counter-clockwise twin; a degenerate one
// contains nothing.
TEST(Classify, OrientationAndDegenerateTriangles) {
  Square s;
  MatrixX3i t(2, 3);
  t << 0, 0, 1, 0, 2, 1;  // degenerate, then T0 clockwise
  const MatrixX3f p = points3({{0.75f, 0.25f}, {0.5f, 0}});
  std::vector<int32_t> label;
  MatrixX3f bary;
  ref::classify(p, -1, s.corners, t, label, bary);
  EXPECT_EQ(label, (std::vector<int32_t>{1, 1}));
  EXPECT_FLOAT_EQ(bary(0, 0), 0.25f);  // weight of corner 0
}

TEST(Classify, DepthGate) {
  Square s;
  const MatrixX3f p = points3({{0.75f, 0.25f}}, -5);
  std::vector<int32_t> label;
  MatrixX3f bary;
  ref::classify(p, -4, s.corners, s.triangles, label, bary);
  EXPECT_EQ(label[0], -1);
  ref::classify(p, -6, s.corners, s.triangles, label, bary);
  EXPECT_EQ(label[0], 0);
}

class ClassifyGpuTest : public VulkanTest {};

void expect_parity(const vk::Device& device, const MatrixX3f& p, float min_z, const MatrixX2f& corners,
                   const MatrixX3i& tris, const char* what) {
  std::vector<int32_t> lc, lg;
  MatrixX3f bc, bg;
  ref::classify(p, min_z, corners, tris, lc, bc);
  Status st = kernels::classify(device, p, min_z, corners, tris, lg, bg);
  ASSERT_TRUE(st.ok()) << st.message();
  int64_t diff = 0, labelled = 0;
  double max_err = 0, sum = 0;
  for (size_t i = 0; i < lc.size(); ++i) {
    diff += lc[i] != lg[i];
    labelled += lc[i] >= 0;
    const double e = (bc.row(i) - bg.row(i)).cwiseAbs().maxCoeff();
    max_err = std::max(max_err, e);
    sum += e;
  }
  std::printf("%s: %zu points, %lld labelled, labels differ at %lld; bary |GPU - CPU| max %.3g mean %.3g\n", what,
              lc.size(), (long long)labelled, (long long)diff, max_err, sum / double(lc.size()));
  EXPECT_EQ(diff, 0);
  EXPECT_LT(max_err, 1e-5);
}

TEST_F(ClassifyGpuTest, EdgesAndVerticesMatchCpu) {
  Square s;
  // Every corner, every edge's midpoint and a lattice that lands on the diagonal exactly.
  std::vector<std::array<float, 2>> xy;
  for (int i = 0; i <= 16; ++i)
    for (int j = 0; j <= 16; ++j) xy.push_back({i / 16.0f, j / 16.0f});
  MatrixX3f p(static_cast<Eigen::Index>(xy.size()), 3);
  for (size_t i = 0; i < xy.size(); ++i) p.row(static_cast<Eigen::Index>(i)) << xy[i][0], xy[i][1], 0;
  expect_parity(device(), p, -1, s.corners, s.triangles, "square lattice");
  // The template's own corners: every landmark is a vertex of several pieces.
  expect_parity(device(), mapping::template_landmarks(), -1e30f, mapping::template_landmarks().leftCols<2>(),
                mapping::super_triangles(), "template landmarks");
}

TEST_F(ClassifyGpuTest, IctMatchesCpu) {
  const LandmarkedMesh& ict = ict_neutral();
  const MatrixX3f lm = landmark_positions(ict.mesh, ict.landmarks);
  auto frame = mapping::canonical_frame(lm);
  ASSERT_TRUE(frame.ok()) << frame.status().message();
  const MatrixX3f c = frame->apply(ict.mesh.V), lc = frame->apply(lm);
  expect_parity(device(), c, lc.col(2).minCoeff() - 3, lc.leftCols<2>(), mapping::super_triangles(),
                "ICT FaceKit vertices");
  for (const LandmarkedMesh& m : landmarked_shared_meshes()) {
    if (m.name == "ict-facekit") continue;
    const MatrixX3f l = landmark_positions(m.mesh, m.landmarks);
    auto f = mapping::canonical_frame(l);
    ASSERT_TRUE(f.ok()) << m.name;
    const MatrixX3f lcan = f->apply(l);
    expect_parity(device(), f->apply(m.mesh.V), lcan.col(2).minCoeff() - 3, lcan.leftCols<2>(),
                  mapping::super_triangles(), m.name.c_str());
  }
}

}  // namespace
}  // namespace facexfer::testing
