// The video stage against a known shape (DESIGN §5, Video): the textured Lee Perry-Smith head
// rendered by the project's own renderer under a known head motion, written to a video file,
// reconstructed like any clip, and compared with the surface each output vertex sees in the
// reference frame (the renderer's triangle-id and barycentric targets give that point exactly).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <unistd.h>

#include "host/io/obj.h"
#include "host/render/camera.h"
#include "host/render/image_io.h"
#include "host/render/renderer.h"
#include "host/sfm/factorization.h"
#include "host/sfm/reconstruct.h"
#include "tests/common/test_data.h"
#include "tests/common/vk_fixture.h"

namespace facexfer {
namespace {

namespace fs = std::filesystem;
using testing::data_path;

constexpr int kFrames = 72;
constexpr int kWidth = 640, kHeight = 480;

// The known motion: yaw +-20 degrees over the clip, pitch +-8 at twice the rate, a little roll.
Eigen::Isometry3f head_pose(int frame) {
  const double t = 2 * M_PI * frame / kFrames;
  const double deg = M_PI / 180;
  Eigen::Isometry3f m = Eigen::Isometry3f::Identity();
  m.linear() = (Eigen::AngleAxisf(float(20 * deg * std::sin(t)), Eigen::Vector3f::UnitY()) *
                Eigen::AngleAxisf(float(8 * deg * std::sin(2 * t)), Eigen::Vector3f::UnitX()) *
                Eigen::AngleAxisf(float(3 * deg * std::cos(t)), Eigen::Vector3f::UnitZ()))
                   .toRotationMatrix();
  return m;
}

render::Camera camera() {
  render::Camera c;
  c.width = kWidth;
  c.height = kHeight;
  c.projection = render::Projection::kPerspective;
  c.fov_y_degrees = 20;  // a webcam a metre away is nearly weak-perspective too
  c.camera_from_world = render::look_at({0, 0, 30}, {0, 0, 0}, {0, 1, 0});
  c.near_depth = 1;
  c.far_depth = 100;
  return c;
}

// A reconstruction against the truth: the surface point each output vertex sees in the reference
// frame, in the head's own coordinates (the pose moves the head, the surface point is in mesh
// coordinates), after a similarity.
struct Score {
  Eigen::Index seen = 0;   // vertices that see the head in the reference frame
  Eigen::MatrixXd truth;   // their true points (seen x 3)
  double e3d = 0;          // % as the paper's: per vertex |X - T| / |T|, origin at the head's centre
  double rel = 0;          // RMS error / RMS spread (independent of the origin)
  double depth_err = 0;    // mean |depth error|, mesh units
  double slope = 0;        // aligned depth regressed on the true depth: > 1 too deep, < 1 too flat
};

Score score(const sfm::Reconstruction& rec, const Mesh& mesh, render::Renderer& renderer,
            const render::GpuMesh& gpu_mesh, const render::Camera& cam) {
  Score sc;
  render::RenderOptions ref_o;
  ref_o.model = head_pose(rec.report.reference_frame);
  auto ref_img = renderer.render(gpu_mesh, cam, ref_o);
  EXPECT_TRUE(ref_img.ok()) << ref_img.status().message();
  if (!ref_img.ok()) return sc;
  const MatrixX3f& X = rec.rig.neutral.V;
  std::vector<Eigen::Index> rows;
  std::vector<Eigen::Vector3d> truth;
  for (Eigen::Index v = 0; v < X.rows(); ++v) {
    const int x = int(std::lround(rec.reference_pixels(v, 0))), y = int(std::lround(rec.reference_pixels(v, 1)));
    if (!ref_img->inside(x, y)) continue;
    const SurfacePoint p = ref_img->surface_point(x, y);
    if (p.triangle < 0) continue;
    Eigen::Vector3d q = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) q += double(p.bary(k)) * mesh.V.row(mesh.F(p.triangle, k)).transpose().cast<double>();
    rows.push_back(v);
    truth.push_back(q);
  }
  const auto n = static_cast<Eigen::Index>(rows.size());
  sc.seen = n;
  if (n < 3) return sc;
  Eigen::MatrixXd A(n, 3), aligned;
  sc.truth.resize(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    A.row(i) = X.row(rows[size_t(i)]).cast<double>();
    sc.truth.row(i) = truth[size_t(i)].transpose();
  }
  const Eigen::MatrixXd& B = sc.truth;
  sc.rel = sfm::similarity_aligned_error(A, B, &aligned);
  const Bounds b = bounds(mesh.V);  // the mesh's origin is its bounding-box centre here
  const Eigen::RowVector3d centre = (0.5 * (b.min + b.max)).cast<double>().transpose();
  for (Eigen::Index i = 0; i < n; ++i) {
    sc.e3d += (aligned.row(i) - B.row(i)).norm() / (B.row(i) - centre).norm();
    sc.depth_err += std::abs(aligned(i, 2) - B(i, 2));
  }
  sc.e3d *= 100.0 / double(n);
  sc.depth_err /= double(n);
  // The similarity fixes one scale for all axes, so the slope shows a face too deep or too flat.
  const double mz = aligned.col(2).mean(), tz = B.col(2).mean();
  double cov = 0, var = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    cov += (aligned(i, 2) - mz) * (B(i, 2) - tz);
    var += (B(i, 2) - tz) * (B(i, 2) - tz);
  }
  sc.slope = cov / var;
  return sc;
}

class SfmSyntheticVideo : public testing::VulkanTest {};

TEST_F(SfmSyntheticVideo, LeePerrySmithUnderKnownMotion) {
  auto mesh = io::read_obj(data_path("lee-perry-smith/LeePerrySmith.obj"));
  ASSERT_TRUE(mesh.ok()) << mesh.status().message();
  auto texture = render::read_image(data_path("lee-perry-smith/Map-COL.jpg"));
  ASSERT_TRUE(texture.ok()) << texture.status().message();
  auto renderer = render::Renderer::create(device());
  ASSERT_TRUE(renderer.ok()) << renderer.status().message();
  auto gpu_mesh = renderer->upload(*mesh, &*texture);
  ASSERT_TRUE(gpu_mesh.ok()) << gpu_mesh.status().message();
  const render::Camera cam = camera();

  // The clip: MJPG in AVI (OpenCV's own writer, no codec library needed), like a webcam's.
  const fs::path dir = fs::temp_directory_path() / ("facexfer_synthetic_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path video = dir / "lee_perry_smith.avi";
  {
    cv::VideoWriter writer(video.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30, cv::Size(kWidth, kHeight));
    ASSERT_TRUE(writer.isOpened());
    for (int f = 0; f < kFrames; ++f) {
      render::RenderOptions o;
      o.model = head_pose(f);
      auto img = renderer->render(*gpu_mesh, cam, o);
      ASSERT_TRUE(img.ok()) << img.status().message();
      cv::Mat rgba(kHeight, kWidth, CV_8UC4, img->rgba.data()), bgr;
      cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
      writer.write(bgr);
    }
  }

  sfm::ReconstructOptions ro;
  ro.stride = 1;
  ro.flow_frames = 30;
  auto rec = sfm::reconstruct(video, ro);
  ASSERT_TRUE(rec.ok()) << rec.status().message();
  const sfm::ReconstructReport& rep = rec->report;
  std::printf("synthetic clip: %d frames, reference %d, %d tracked, %d vertices, landmark RMS %.2f px, "
              "widest rotation %.1f deg, nose depth %.2f cm\n",
              kFrames, rep.reference_frame, rep.frames_tracked, rep.vertices, rep.landmark_rms_px,
              rep.max_rotation_deg, rep.nose_depth_cm);
  ASSERT_GE(rep.reference_frame, 0);

  const Score sc = score(*rec, *mesh, *renderer, *gpu_mesh, cam);
  const Eigen::Index n = sc.seen;
  const Eigen::MatrixXd& B = sc.truth;
  std::printf("%lld of %lld vertices see the head in the reference frame\n", (long long)n,
              (long long)rec->rig.neutral.V.rows());
  ASSERT_GT(n, rec->rig.neutral.V.rows() * 9 / 10);
  const double diag = (mesh->V.colwise().maxCoeff() - mesh->V.colwise().minCoeff()).norm();
  std::printf("after Procrustes: e3D %.2f %%, RMS error / RMS spread %.3f, mean |depth error| %.3f units "
              "(head diagonal %.1f), depth slope (reconstructed / true) %.3f\n",
              sc.e3d, sc.rel, sc.depth_err, diag, sc.slope);
  {
    // The same points with exact tracks (each true point projected under every frame's pose):
    // what the factorization's camera model leaves, without any tracking error.
    const Bounds b = bounds(mesh->V);
    const Eigen::RowVector3d centre = (0.5 * (b.min + b.max)).cast<double>().transpose();
    const int nf = kFrames / 2;
    Eigen::MatrixXd W(2 * nf, n);
    for (int f = 0; f < nf; ++f) {
      const int frame = (rep.reference_frame + 2 * f) % kFrames;  // the reference first
      for (Eigen::Index i = 0; i < n; ++i) {
        const Eigen::Vector3f p = B.row(i).transpose().cast<float>();
        const Eigen::Vector2f px = cam.project(head_pose(frame) * p);
        W(2 * f, i) = px.x();
        W(2 * f + 1, i) = px.y();
      }
    }
    auto fx = sfm::factorize_rigid(W, sfm::MatrixXb::Constant(nf, n, true));
    ASSERT_TRUE(fx.ok()) << fx.status().message();
    Eigen::MatrixXd al;
    double rel_exact = sfm::similarity_aligned_error(fx->points, B, &al);
    sfm::Factorization flipped = *fx;
    sfm::reflect_depth(flipped);
    Eigen::MatrixXd al2;
    const double rel2 = sfm::similarity_aligned_error(flipped.points, B, &al2);
    if (rel2 < rel_exact) {
      rel_exact = rel2;
      al = al2;
    }
    double e = 0;
    for (Eigen::Index i = 0; i < n; ++i) e += (al.row(i) - B.row(i)).norm() / (B.row(i) - centre).norm();
    std::printf("exact tracks, %d frames: e3D %.2f %%, RMS error / RMS spread %.3f\n", nf, 100 * e / double(n),
                rel_exact);
  }
  // The same clip with the flow on the frames as they are (no high-pass): the head turns under a
  // light fixed to the camera, and the flow follows the shading. Measured: 3.7 % against 1.8 %.
  sfm::ReconstructOptions raw = ro;
  raw.flow_highpass = 0;
  auto rec_raw = sfm::reconstruct(video, raw);
  ASSERT_TRUE(rec_raw.ok()) << rec_raw.status().message();
  const Score sc_raw = score(*rec_raw, *mesh, *renderer, *gpu_mesh, cam);
  std::printf("flow without the high-pass: e3D %.2f %%, RMS error / RMS spread %.3f, depth slope %.3f\n", sc_raw.e3d,
              sc_raw.rel, sc_raw.slope);

  // The target.
  EXPECT_LE(sc.e3d, 2.0);
  EXPECT_GT(sc.slope, 0.9);
  EXPECT_LT(sc.slope, 1.1);
  EXPECT_LT(sc.e3d, sc_raw.e3d);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace facexfer
