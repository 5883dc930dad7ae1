// The offscreen renderer (host/render): the mesh lands where the camera says, the geometry
// targets lift a pixel exactly onto the visible surface, colours follow texture / vertex colours,
// and output is deterministic. Validation-clean by the fixture.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "host/io/landmarks_json.h"
#include "host/io/obj.h"
#include "host/render/camera.h"
#include "host/render/image_io.h"
#include "host/render/lift.h"
#include "host/render/renderer.h"
#include "tests/common/test_data.h"
#include "tests/common/vk_fixture.h"

namespace facexfer {
namespace {

using render::Camera;
using render::RenderImages;

class RendererTest : public testing::VulkanTest {
 protected:
  static void SetUpTestSuite() {
    VulkanTest::SetUpTestSuite();
    auto m = io::read_obj(testing::data_path("ict-facekit/generic_neutral_mesh.obj"));
    ASSERT_TRUE(m.ok()) << m.status().message();
    ict_ = new Mesh(std::move(*m));
    auto lm = io::read_landmarks_json(testing::data_path("ict-facekit/vertex_indices.json"), *ict_);
    ASSERT_TRUE(lm.ok()) << lm.status().message();
    ict_landmarks_ = new Landmarks(std::move(*lm));
  }
  static void TearDownTestSuite() {
    delete ict_;
    delete ict_landmarks_;
    ict_ = nullptr;
    ict_landmarks_ = nullptr;
    VulkanTest::TearDownTestSuite();
  }
  render::Renderer& renderer() {
    if (!renderer_) {
      auto r = render::Renderer::create(device());
      EXPECT_TRUE(r.ok()) << r.status().message();
      renderer_.emplace(std::move(*r));
    }
    return *renderer_;
  }
  void TearDown() override {
    renderer_.reset();
    VulkanTest::TearDown();
  }

  static Mesh* ict_;
  static Landmarks* ict_landmarks_;
  std::optional<render::Renderer> renderer_;
};
Mesh* RendererTest::ict_ = nullptr;
Landmarks* RendererTest::ict_landmarks_ = nullptr;

// Nearest hit of the ray o + t d (t > 0) with the mesh's triangles (Moller-Trumbore), CPU.
float ray_cast(const Mesh& m, const Eigen::Isometry3f& model, const Eigen::Vector3f& o, const Eigen::Vector3f& d) {
  float best = std::numeric_limits<float>::infinity();
  for (Eigen::Index t = 0; t < m.F.rows(); ++t) {
    const Eigen::Vector3f a = model * Eigen::Vector3f(m.V.row(m.F(t, 0)));
    const Eigen::Vector3f b = model * Eigen::Vector3f(m.V.row(m.F(t, 1)));
    const Eigen::Vector3f c = model * Eigen::Vector3f(m.V.row(m.F(t, 2)));
    const Eigen::Vector3f e1 = b - a, e2 = c - a, p = d.cross(e2);
    const float det = e1.dot(p);
    if (std::abs(det) < 1e-12f) continue;
    const Eigen::Vector3f s = o - a;
    const float u = s.dot(p) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3f q = s.cross(e1);
    const float v = d.dot(q) / det;
    if (v < 0 || u + v > 1) continue;
    const float tt = e2.dot(q) / det;
    if (tt > 0 && tt < best) best = tt;
  }
  return best;
}

// For every covered pixel of a coarse grid: the lifted surface point projects back onto that
// pixel's centre and has the rendered depth; and it is the nearest surface along the pixel's ray
// (CPU ray cast), so the depth test picked the visible triangle.
void check_lifting(const Mesh& mesh, const Camera& cam, const Eigen::Isometry3f& model, const RenderImages& img,
                   int step, int ray_casts) {
  double max_px = 0, sum_px = 0, max_depth = 0, max_ray = 0;
  int n = 0, cast = 0;
  for (int y = step / 2; y < img.height; y += step) {
    for (int x = step / 2; x < img.width; x += step) {
      const SurfacePoint sp = img.surface_point(x, y);
      if (sp.triangle < 0) continue;
      ASSERT_LT(sp.triangle, mesh.num_faces());
      ASSERT_NEAR(sp.bary.sum(), 1.f, 1e-5f);
      ASSERT_GE(sp.bary.minCoeff(), -1e-3f) << "pixel " << x << "," << y;
      const Eigen::Vector3f world = model * landmark_position(mesh, sp);
      const Eigen::Vector3f pc = cam.camera_from_world * world;
      const Eigen::Vector2f px = cam.project_camera(pc);
      const double e = (px - Eigen::Vector2f(x, y)).norm();
      max_px = std::max(max_px, e);
      sum_px += e;
      ++n;
      const float depth = img.depth[static_cast<size_t>(y) * img.width + x];
      max_depth = std::max(max_depth, static_cast<double>(std::abs(depth + pc.z())));
      if (cast < ray_casts) {
        // The pixel's ray in world space.
        const Eigen::Isometry3f world_from_camera = cam.camera_from_world.inverse();
        Eigen::Vector3f o, d;
        if (cam.projection == render::Projection::kOrthographic) {
          o = world_from_camera * Eigen::Vector3f(pc.x(), pc.y(), 0.f);
          d = world_from_camera.linear() * Eigen::Vector3f(0, 0, -1);
        } else {
          o = world_from_camera.translation();
          d = (world - o).normalized();
        }
        const float t_cpu = ray_cast(mesh, model, o, d);
        const float t_gpu = (world - o).norm();
        max_ray = std::max(max_ray, static_cast<double>(std::abs(t_cpu - t_gpu)));
        ++cast;
      }
    }
  }
  ASSERT_GT(n, 50) << "too few covered pixels: the mesh is not where the camera looks";
  std::printf("lifting: %d pixels, reprojection mean %.2e max %.2e px, depth max %.2e, ray-cast (%d) max %.2e\n", n,
              sum_px / n, max_px, max_depth, cast, max_ray);
  EXPECT_LT(max_px, 0.02) << "a lifted point must project onto its pixel centre";
  EXPECT_LT(max_depth, 1e-3);
  EXPECT_LT(max_ray, 1e-3) << "the rendered surface must be the nearest one along the ray";
}

TEST_F(RendererTest, FrontalIctNoseAtTheCentreAndBackgroundIsEmpty) {
  // A camera aimed at the nose tip (landmark 30) from +Z: the centre pixel (odd size) must see a
  // triangle within a few millimetres of it.
  const Eigen::Vector3f nose = landmark_position(*ict_, ict_landmarks_->points[30]);
  Camera cam;
  cam.width = cam.height = 255;
  cam.ortho_height = 40.f;  // cm
  cam.camera_from_world = render::look_at(nose + Eigen::Vector3f(0, 0, 60), nose, Eigen::Vector3f::UnitY());
  cam.near_depth = 1.f;
  cam.far_depth = 200.f;
  auto img = renderer().render(*ict_, cam);
  ASSERT_TRUE(img.ok()) << img.status().message();
  const SurfacePoint centre = img->surface_point(127, 127);
  ASSERT_GE(centre.triangle, 0);
  const Eigen::Vector3f p = landmark_position(*ict_, centre);
  std::printf("centre pixel: triangle %d, %.3f cm from the nose tip\n", centre.triangle, (p - nose).norm());
  EXPECT_LT((p - nose).norm(), 0.3f);
  EXPECT_LT(img->depth[127 * 255 + 127], 60.f + 0.3f);
  // The nose is the nearest part of the face: no covered pixel is nearer the camera.
  float nearest = std::numeric_limits<float>::infinity();
  for (float d : img->depth) nearest = std::min(nearest, d);
  EXPECT_NEAR(nearest, 60.f, 0.3f);

  // Corners are background: no triangle, zero barycentrics, infinite depth, alpha 0.
  for (auto [x, y] : {std::pair{0, 0}, {254, 0}, {0, 254}, {254, 254}}) {
    const size_t i = static_cast<size_t>(y) * 255 + x;
    EXPECT_EQ(img->triangle[i], -1);
    EXPECT_TRUE(std::isinf(img->depth[i]));
    EXPECT_EQ(img->rgba[4 * i + 3], 0);
    EXPECT_EQ(img->bary[2 * i], 0.f);
  }
  // The face fills part of the view, not all of it.
  size_t covered = 0;
  for (int32_t t : img->triangle) covered += t >= 0;
  EXPECT_GT(covered, img->triangle.size() / 4);
  EXPECT_LT(covered, img->triangle.size());
}

TEST_F(RendererTest, LiftingReproducesThePointSeenOrthographic) {
  render::FramingOptions fo;
  fo.width = 200;
  fo.height = 160;
  auto cam = render::frame_mesh(ict_->V, Eigen::Vector3f::UnitZ(), Eigen::Vector3f::UnitY(), fo);
  ASSERT_TRUE(cam.ok());
  auto img = renderer().render(*ict_, *cam);
  ASSERT_TRUE(img.ok()) << img.status().message();
  check_lifting(*ict_, *cam, Eigen::Isometry3f::Identity(), *img, 5, 40);
}

TEST_F(RendererTest, LiftingReproducesThePointSeenPerspectiveWithHeadMotion) {
  // A rigid head motion through RenderOptions::model (the synthetic-video path) and a perspective
  // camera from a three-quarter view.
  render::FramingOptions fo;
  fo.width = fo.height = 180;
  fo.projection = render::Projection::kPerspective;
  fo.yaw_degrees = 35.f;
  auto cam = render::frame_mesh(ict_->V, Eigen::Vector3f::UnitZ(), Eigen::Vector3f::UnitY(), fo);
  ASSERT_TRUE(cam.ok());
  render::RenderOptions ro;
  ro.model = Eigen::Translation3f(1.f, -0.5f, 2.f) * Eigen::AngleAxisf(0.2f, Eigen::Vector3f(0.3f, 1.f, 0.1f).normalized());
  auto img = renderer().render(*ict_, *cam, ro);
  ASSERT_TRUE(img.ok()) << img.status().message();
  check_lifting(*ict_, *cam, ro.model, *img, 5, 40);
}

TEST_F(RendererTest, DeterministicAcrossCallsAndRenderers) {
  render::FramingOptions fo;
  fo.width = fo.height = 160;
  auto cam = render::frame_mesh(ict_->V, Eigen::Vector3f::UnitZ(), Eigen::Vector3f::UnitY(), fo);
  ASSERT_TRUE(cam.ok());
  auto a = renderer().render(*ict_, *cam);
  ASSERT_TRUE(a.ok());
  // A different size in between (targets are re-made), then the same again on a new renderer.
  Camera other = *cam;
  other.width = 97;
  ASSERT_TRUE(renderer().render(*ict_, other).ok());
  auto fresh = render::Renderer::create(device());
  ASSERT_TRUE(fresh.ok());
  auto b = fresh->render(*ict_, *cam);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(a->rgba, b->rgba);
  EXPECT_EQ(a->triangle, b->triangle);
  EXPECT_EQ(a->bary, b->bary);
  EXPECT_EQ(a->depth, b->depth);
}

// A unit square in the XY plane facing +Z, two triangles, UVs covering 0..1:
//   3 ---- 2      v = 1 at the top, so texture row 0 (the image's top) lands at the top.
//   |  \   |
//   0 ---- 1
Mesh unit_square() {
  Mesh m;
  m.V.resize(4, 3);
  m.V << -1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0;
  m.F.resize(2, 3);
  m.F << 0, 1, 2, 0, 2, 3;
  m.UV.resize(4, 2);
  m.UV << 0, 0, 1, 0, 1, 1, 0, 1;
  m.FUV = m.F;
  m.face_polygon = {0, 1};
  m.polygon_sizes = {3, 3};
  return m;
}

Camera square_camera() {
  Camera cam;
  cam.width = cam.height = 64;
  cam.ortho_height = 2.f;  // the square fills the image exactly
  cam.camera_from_world = render::look_at({0, 0, 5}, {0, 0, 0}, Eigen::Vector3f::UnitY());
  cam.near_depth = 1.f;
  cam.far_depth = 10.f;
  return cam;
}

TEST_F(RendererTest, TextureIsSampledUpright) {
  // 2x2 texture: top row red, green; bottom row blue, white (file order: top row first).
  render::ImageRGBA8 tex{2, 2, {255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 255}};
  const Mesh sq = unit_square();
  auto img = renderer().render(sq, square_camera(), {}, &tex);
  ASSERT_TRUE(img.ok()) << img.status().message();
  // Lambert factor for a normal along the view axis (see render_surface_fs.frag).
  const float shade = 0.25f + 0.75f * Eigen::Vector3f(0.25f, 0.35f, 1.f).normalized().z();
  auto px = [&](int x, int y) {
    const uint8_t* p = &img->rgba[4 * (static_cast<size_t>(y) * 64 + x)];
    return Eigen::Vector3f(static_cast<float>(p[0]) / 255.f, static_cast<float>(p[1]) / 255.f,
                           static_cast<float>(p[2]) / 255.f);
  };
  const Eigen::Vector3f expect_tl = Eigen::Vector3f(1, 0, 0) * shade, expect_tr = Eigen::Vector3f(0, 1, 0) * shade;
  const Eigen::Vector3f expect_bl = Eigen::Vector3f(0, 0, 1) * shade, expect_br = Eigen::Vector3f(1, 1, 1) * shade;
  // Texel centres sit a quarter of the image from each side (pixel 15.5); at pixels 16 and 47
  // bilinear filtering mixes in up to ~3 % of the neighbouring texels, hence 0.05 (a flipped
  // or mirrored texture would be off by ~0.9).
  EXPECT_LT((px(16, 16) - expect_tl).cwiseAbs().maxCoeff(), 0.05f) << px(16, 16).transpose();
  EXPECT_LT((px(47, 16) - expect_tr).cwiseAbs().maxCoeff(), 0.05f) << px(47, 16).transpose();
  EXPECT_LT((px(16, 47) - expect_bl).cwiseAbs().maxCoeff(), 0.05f) << px(16, 47).transpose();
  EXPECT_LT((px(47, 47) - expect_br).cwiseAbs().maxCoeff(), 0.05f) << px(47, 47).transpose();
  // Which triangle: 0 below the diagonal (bottom-right), 1 above it (top-left).
  EXPECT_EQ(img->triangle_at(50, 10), 1);
  EXPECT_EQ(img->triangle_at(60, 60), 0);
  EXPECT_EQ(img->triangle_at(3, 3), 1);
}

TEST_F(RendererTest, VertexColoursAndSkinGrey) {
  Mesh sq = unit_square();
  sq.C = MatrixX3f::Zero(4, 3);
  sq.C.col(1).setOnes();  // green
  auto coloured = renderer().render(sq, square_camera());
  ASSERT_TRUE(coloured.ok());
  const uint8_t* p = &coloured->rgba[4 * (32 * 64 + 32)];
  EXPECT_EQ(p[0], 0);
  EXPECT_GT(p[1], 200);
  EXPECT_EQ(p[2], 0);
  EXPECT_EQ(p[3], 255);
  render::RenderOptions ro;
  ro.use_vertex_colors = false;
  auto grey = renderer().render(sq, square_camera(), ro);
  ASSERT_TRUE(grey.ok());
  const uint8_t* q = &grey->rgba[4 * (32 * 64 + 32)];
  EXPECT_GT(q[0], q[1]);  // skin: more red than green than blue
  EXPECT_GT(q[1], q[2]);
}

TEST_F(RendererTest, ErrorsAreValues) {
  const Mesh sq = unit_square();
  Camera bad = square_camera();
  bad.width = 0;
  EXPECT_FALSE(renderer().render(sq, bad).ok());
  Mesh no_uv = sq;
  no_uv.UV.resize(0, 2);
  no_uv.FUV.resize(0, 3);
  render::ImageRGBA8 tex{1, 1, {1, 2, 3, 4}};
  auto r = renderer().render(no_uv, square_camera(), {}, &tex);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("texture coordinates"), std::string::npos);
  EXPECT_FALSE(render::frame_mesh(sq.V, Eigen::Vector3f::UnitY(), Eigen::Vector3f::UnitY()).ok());
}

TEST(LiftTest, BackgroundPointsMoveToTheNearestCoveredPixel) {
  // 5x4 image, covered pixels marked #:   . . . . .
  //                                       . . . # #
  //                                       . . . # .
  //                                       . . . . .
  RenderImages img;
  img.width = 5;
  img.height = 4;
  img.triangle.assign(20, -1);
  img.bary.assign(40, 0.f);
  img.depth.assign(20, std::numeric_limits<float>::infinity());
  for (int i : {8, 9, 13}) {
    img.triangle[i] = i;
    img.bary[2 * i] = 0.25f;
    img.bary[2 * i + 1] = 0.5f;
  }
  const std::vector<Eigen::Vector2f> pts = {{3, 1}, {0.6f, 2.2f}, {4, 3}, {10, -3}};
  auto lifted = render::lift_points(img, pts, {.max_radius = 3});
  ASSERT_TRUE(lifted.ok()) << lifted.status().message();
  EXPECT_EQ((*lifted)[0].point.triangle, 8);
  EXPECT_EQ((*lifted)[0].moved_pixels, 0.f);
  EXPECT_TRUE((*lifted)[0].point.bary.isApprox(Eigen::Vector3f(0.25f, 0.25f, 0.5f)));
  EXPECT_EQ((*lifted)[1].point.triangle, 13);  // (1,2) -> (3,2) at distance 2
  EXPECT_EQ((*lifted)[2].point.triangle, 13);  // (4,3) -> (3,2) at sqrt 2, before (4,1) at 2
  EXPECT_EQ((*lifted)[3].point.triangle, 9);   // clamped to (4,0): (4,1) at distance 1
  EXPECT_FALSE(render::lift_points(img, std::vector<Eigen::Vector2f>{{0, 3}}, {.max_radius = 2}).ok());
}

TEST(LiftTest, FrontSnapMovesAPointSeenThroughAnOpeningOntoTheMargin) {
  // One row of 7 pixels; depth 1 on the "lips" (x <= 2, x >= 5), depth 9 in the "mouth" between:
  //   x:     0 1 2 3 4 5 6
  //   depth: 1 1 1 9 9 1 1
  RenderImages img;
  img.width = 7;
  img.height = 1;
  img.triangle = {0, 1, 2, 3, 4, 5, 6};
  img.bary.assign(14, 0.f);
  img.depth = {1, 1, 1, 9, 9, 1, 1};
  const std::vector<Eigen::Vector2f> pts = {{3, 0}, {4, 0}};
  render::LiftOptions o;
  o.max_radius = 3;
  o.front_radius = 2;
  o.front_tolerance = 2.f;
  auto snapped = render::lift_points(img, pts, o);
  ASSERT_TRUE(snapped.ok());
  EXPECT_EQ((*snapped)[0].point.triangle, 2);  // the nearest front pixel (x = 2, one away)
  EXPECT_TRUE((*snapped)[0].snapped_to_front);
  EXPECT_EQ((*snapped)[1].point.triangle, 5);
  // A step smaller than the tolerance is left alone.
  o.front_tolerance = 10.f;
  auto kept = render::lift_points(img, pts, o);
  ASSERT_TRUE(kept.ok());
  EXPECT_EQ((*kept)[0].point.triangle, 3);
  EXPECT_FALSE((*kept)[0].snapped_to_front);
}

}  // namespace
}  // namespace facexfer
