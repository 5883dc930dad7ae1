// vertex_normals: the GPU kernel against its CPU reference on every shared mesh, and the
// reference itself on hand-made meshes with known answers.
#include <gtest/gtest.h>

#include <cmath>

#include "cpu_reference/vertex_normals.h"
#include "host/io/obj.h"
#include "kernels/vertex_normals.h"
#include "tests/common/test_data.h"
#include "tests/common/vk_fixture.h"

namespace facexfer {
namespace {

// A unit square in the XY plane, counter-clockwise seen from +Z:
//   3 --- 2
//   | \ 1 |
//   | 0 \ |
//   0 --- 1
TEST(VertexNormalsReference, FlatSquareFacesPlusZ) {
  MatrixX3f V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  MatrixX3i F(2, 3);
  F << 0, 1, 3, 1, 2, 3;
  MatrixX3f N = ref::vertex_normals(V, F);
  for (int v = 0; v < 4; ++v) EXPECT_TRUE(N.row(v).isApprox(Eigen::RowVector3f(0, 0, 1))) << v;
}

// Two triangles at a right-angle fold sharing the edge 0-1 (along X); the one in the XY plane
// has area 2, the one in the XZ plane (vertex 3 at z = 1/2) area 1/2, so the shared vertices'
// normal leans 4:1 to +Z.
//   z            triangle 0 = (0, 1, 2): XY plane, area 2, normal +Z
//   |  3         triangle 1 = (1, 0, 3): XZ plane, area 1/2, normal +Y
//   0 ---- 1 -- x
//    \ 2 (y = 2)
TEST(VertexNormalsReference, WeightsByArea) {
  MatrixX3f V(4, 3);
  V << 0, 0, 0, 2, 0, 0, 0, 2, 0, 0, 0, 0.5f;
  MatrixX3i F(2, 3);
  F << 0, 1, 2, 1, 0, 3;
  MatrixX3f N = ref::vertex_normals(V, F);
  Eigen::Vector3f c1 = (V.row(1) - V.row(0)).cross(V.row(2) - V.row(0));
  Eigen::Vector3f c2 = (V.row(0) - V.row(1)).cross(V.row(3) - V.row(1));
  ASSERT_NEAR(c1.norm() / c2.norm(), 4.0f, 1e-6f);  // the drawing's premise
  Eigen::Vector3f expected = (c1 + c2).normalized();
  EXPECT_TRUE(N.row(0).transpose().isApprox(expected, 1e-6f)) << N.row(0);
  EXPECT_GT(N(0, 2), 0.0f);
  EXPECT_NEAR(std::atan2(N(0, 1), N(0, 2)), std::atan2(1.0f, 4.0f), 1e-5f);
}

TEST(VertexNormalsReference, IsolatedVertexGetsZero) {
  MatrixX3f V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 5, 5, 5;
  MatrixX3i F(1, 3);
  F << 0, 1, 2;
  MatrixX3f N = ref::vertex_normals(V, F);
  EXPECT_EQ(N.row(3), Eigen::RowVector3f::Zero());
}

class VertexNormalsParity : public testing::VulkanTest, public ::testing::WithParamInterface<std::string> {};

// Tolerance: both sides sum the same float cross products in the same order; the GPU may fuse
// multiply-adds, so components differ by a few ulps of the sum before normalisation. 1e-4 on a
// unit vector is ~0.006 degrees. Vertices whose summed cross product is nearly zero (degenerate
// fans) amplify that difference and are counted separately.
TEST_P(VertexNormalsParity, GpuMatchesCpuReference) {
  auto mesh = io::read_obj(testing::data_path(GetParam()));
  ASSERT_TRUE(mesh.ok()) << mesh.status().message();
  MatrixX3f cpu = ref::vertex_normals(mesh->V, mesh->F);
  auto gpu = kernels::vertex_normals(device(), mesh->V, mesh->F);
  ASSERT_TRUE(gpu.ok()) << gpu.status().message();
  ASSERT_EQ(gpu->rows(), cpu.rows());
  double max_err = 0, sum_err = 0;
  for (Eigen::Index v = 0; v < cpu.rows(); ++v) {
    double e = (gpu->row(v) - cpu.row(v)).cwiseAbs().maxCoeff();
    max_err = std::max(max_err, e);
    sum_err += e;
  }
  std::printf("[parity] vertex_normals %-40s #V=%6ld max=%.3g mean=%.3g\n", GetParam().c_str(), (long)cpu.rows(),
              max_err, sum_err / cpu.rows());
  EXPECT_LT(max_err, 1e-4);
  // And the reference is what it claims: unit length, or zero for vertices without area.
  for (Eigen::Index v = 0; v < cpu.rows(); ++v) {
    float n = cpu.row(v).norm();
    ASSERT_TRUE(n == 0.0f || std::abs(n - 1.0f) < 1e-5f) << "vertex " << v << " |n| = " << n;
  }
}

INSTANTIATE_TEST_SUITE_P(SharedMeshes, VertexNormalsParity, ::testing::ValuesIn(testing::shared_neutral_meshes()),
                         [](const auto& param_info) {
                           std::string s = param_info.param.substr(0, param_info.param.find('/'));
                           for (auto& c : s) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
                           return s;
                         });

}  // namespace
}  // namespace facexfer
