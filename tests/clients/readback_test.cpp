// facexfer as a client of its own GLB: the file clients.convert_ict made from the ICT FaceKit
// folder reads back with the folder's positions, triangles, polygons, expressions and landmarks.
#include <gtest/gtest.h>

#include <cstdlib>

#include "host/io/gltf.h"
#include "host/io/rig.h"
#include "tests/common/test_data.h"

namespace facexfer {
namespace {

TEST(clientsReadback, IctGlbMatchesTheObjFolder) {
  const char* glb = std::getenv("FACEXFER_CLIENT_GLB");
  ASSERT_TRUE(glb && *glb) << "FACEXFER_CLIENT_GLB is not set: run this through ctest (test clients.facexfer_readback)";
  auto from_glb = io::read_gltf(glb);
  ASSERT_TRUE(from_glb.ok()) << from_glb.status().message();
  auto from_objs = io::load_rig(testing::data_path("ict-facekit"));
  ASSERT_TRUE(from_objs.ok()) << from_objs.status().message();
  const Rig& a = *from_objs;
  const Rig& b = *from_glb;

  EXPECT_EQ(b.neutral.V, a.neutral.V) << "positions are stored as the floats they are";
  EXPECT_EQ(b.neutral.F, a.neutral.F);
  EXPECT_EQ(b.neutral.polygon_sizes, a.neutral.polygon_sizes);
  EXPECT_EQ(b.neutral.face_polygon, a.neutral.face_polygon);
  ASSERT_TRUE(b.neutral.has_uv());
  float uv_err = 0;
  for (Eigen::Index t = 0; t < a.neutral.F.rows(); ++t)
    for (int c = 0; c < 3; ++c)
      uv_err = std::max(uv_err, (a.neutral.UV.row(a.neutral.FUV(t, c)) - b.neutral.UV.row(b.neutral.FUV(t, c)))
                                    .cwiseAbs()
                                    .maxCoeff());
  EXPECT_LT(uv_err, 1e-6f);
  ASSERT_EQ(b.names, a.names);
  float delta_err = 0;
  for (size_t k = 0; k < a.deltas.size(); ++k)
    delta_err = std::max(delta_err, (a.deltas[k] - b.deltas[k]).cwiseAbs().maxCoeff());
  EXPECT_EQ(delta_err, 0.0f);
  ASSERT_EQ(b.landmarks.points.size(), 68u);
  for (size_t i = 0; i < 68; ++i) EXPECT_EQ(b.landmarks.points[i].vertex, a.landmarks.points[i].vertex) << i;
  std::printf("[clientsReadback] %s: %lld vertices, %zu expressions, max |delta diff| %g, max |uv diff| %g\n", glb,
              static_cast<long long>(b.neutral.num_vertices()), b.names.size(), delta_err, uv_err);
}

}  // namespace
}  // namespace facexfer
