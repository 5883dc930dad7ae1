// Tomasi-Kanade factorization on synthetic tracks: known 3D points seen by known weak-perspective
// cameras; the shape must come back up to a similarity (and the orthographic depth reflection,
// which no set of orthographic views can tell apart), with noise and with missing tracks.
#include "host/sfm/factorization.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <random>

namespace facexfer::sfm {
namespace {

struct Scene {
  Eigen::MatrixXd points;   // n x 3
  Eigen::MatrixXd W;        // 2f x n
  MatrixXb visible;         // f x n
  Eigen::MatrixXd cameras;  // 2f x 3, the true s * R rows
  Eigen::VectorXd shift;    // 2f, the true translations
};

// A face-sized blob (about 150 x 180 x 60 units) seen by f cameras turning up to `max_deg`
// about random axes, with per-frame scale 0.8..1.2 and translations of tens of pixels.
Scene make_scene(int f, int n, double max_deg, double noise_px, double missing, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> g(0, 1);
  Scene s;
  s.points.resize(n, 3);
  for (int j = 0; j < n; ++j) s.points.row(j) << 75 * u(rng), 90 * u(rng), 30 * u(rng) + 20 * std::cos(2 * u(rng));
  s.W.resize(2 * f, n);
  s.visible = MatrixXb::Constant(f, n, true);
  s.cameras.resize(2 * f, 3);
  s.shift.resize(2 * f);
  for (int i = 0; i < f; ++i) {
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    double scale = 1.0;
    Eigen::Vector2d t(200, 150);
    if (i > 0) {
      Eigen::Vector3d axis(u(rng), u(rng), 0.3 * u(rng));
      R = Eigen::AngleAxisd(max_deg * u(rng) * M_PI / 180.0, axis.normalized()).toRotationMatrix();
      scale = 1.0 + 0.2 * u(rng);
      t += Eigen::Vector2d(30 * u(rng), 30 * u(rng));
    }
    s.cameras.middleRows<2>(2 * i) = scale * R.topRows<2>();
    s.shift.segment<2>(2 * i) = t;
    for (int j = 0; j < n; ++j) {
      Eigen::Vector3d p = R * s.points.row(j).transpose();
      s.W(2 * i, j) = scale * p.x() + t.x() + noise_px * g(rng);
      s.W(2 * i + 1, j) = scale * p.y() + t.y() + noise_px * g(rng);
      if (i > 0 && (u(rng) + 1) / 2 < missing) {
        s.visible(i, j) = false;
        s.W(2 * i, j) = s.W(2 * i + 1, j) = std::nan("");
      }
    }
  }
  return s;
}

// The best any method can do from these noisy tracks: the points triangulated with the true
// cameras (least squares over the visible frames), as a relative error up to similarity.
double oracle_error(const Scene& s) {
  Eigen::MatrixXd P(s.points.rows(), 3);
  for (int j = 0; j < s.points.rows(); ++j) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (int i = 0; i < s.visible.rows(); ++i) {
      if (!s.visible(i, j)) continue;
      for (int r = 0; r < 2; ++r) {
        Eigen::Vector3d m = s.cameras.row(2 * i + r).transpose();
        A += m * m.transpose();
        b += m * (s.W(2 * i + r, j) - s.shift(2 * i + r));
      }
    }
    P.row(j) = A.ldlt().solve(b).transpose();
  }
  return similarity_aligned_error(P, s.points);
}

// Relative shape error up to similarity, the better of the two reflections, and the worse one.
std::pair<double, double> shape_errors(const Factorization& fac, const Eigen::MatrixXd& truth) {
  Eigen::MatrixXd mirrored = fac.points;
  mirrored.col(2) *= -1;
  double a = similarity_aligned_error(fac.points, truth), b = similarity_aligned_error(mirrored, truth);
  return {std::min(a, b), std::max(a, b)};
}

TEST(SfmFactorization, ExactTracksGiveTheExactShape) {
  Scene s = make_scene(12, 300, 25, 0.0, 0.0, 1);
  auto fac = factorize_rigid(s.W, s.visible);
  ASSERT_TRUE(fac.ok()) << fac.status().message();
  auto [err, mirror_err] = shape_errors(*fac, s.points);
  std::printf("noise-free: relative shape error %.3g (other reflection %.3g), RMS %.3g px, rotation %.1f deg\n", err,
              mirror_err, fac->rms, fac->max_rotation_deg);
  EXPECT_LT(err, 1e-6);
  EXPECT_GT(mirror_err, 0.05);  // the reflection is a real ambiguity the test had to resolve
  EXPECT_LT(fac->rms, 1e-6);
  // Frame 0 is the reference: scale 1, its image positions are the shape's x, y.
  EXPECT_NEAR(fac->scales(0), 1.0, 1e-12);
  for (int j = 0; j < 5; ++j) {
    Eigen::Vector2d r = reprojection_residual(*fac, s.W, 0, j);
    EXPECT_LT(r.norm(), 1e-6);
  }
}

TEST(SfmFactorization, NoisyTracks) {
  Scene s = make_scene(20, 400, 20, 0.5, 0.0, 2);
  auto fac = factorize_rigid(s.W, s.visible);
  ASSERT_TRUE(fac.ok()) << fac.status().message();
  auto [err, mirror_err] = shape_errors(*fac, s.points);
  const double oracle = oracle_error(s);
  std::printf("noise 0.5 px: relative shape error %.4f (with the true cameras %.4f; other reflection %.4f), RMS %.3f px\n",
              err, oracle, mirror_err, fac->rms);
  EXPECT_LT(err, 0.02);
  EXPECT_LT(err, 1.5 * oracle);  // close to what the true cameras allow
  EXPECT_LT(fac->rms, 0.6);  // about the noise: the model fits the signal, not the noise
  EXPECT_GT(mirror_err, 5 * err);
}

TEST(SfmFactorization, NoisyTracksWithMissingEntries) {
  Scene s = make_scene(20, 400, 20, 0.5, 0.3, 3);
  const double missing = 1.0 - static_cast<double>(s.visible.count()) / static_cast<double>(s.visible.size());
  auto fac = factorize_rigid(s.W, s.visible);
  ASSERT_TRUE(fac.ok()) << fac.status().message();
  auto [err, mirror_err] = shape_errors(*fac, s.points);
  const double oracle = oracle_error(s);
  std::printf("noise 0.5 px, %.0f%% missing: relative shape error %.4f (with the true cameras %.4f; other reflection "
              "%.4f), RMS %.3f px\n",
              100 * missing, err, oracle, mirror_err, fac->rms);
  EXPECT_GT(missing, 0.2);
  EXPECT_LT(err, 0.02);
  EXPECT_LT(err, 1.5 * oracle);
  EXPECT_LT(fac->rms, 0.6);
  // Imputed entries: the model's prediction where the track was missing matches the truth.
  Scene clean = make_scene(20, 400, 20, 0.0, 0.0, 3);
  double sum = 0;
  int cnt = 0;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 400; ++j)
      if (!s.visible(i, j)) sum += reprojection_residual(*fac, clean.W, i, j).squaredNorm(), ++cnt;
  double imputed_rms = std::sqrt(sum / cnt);
  std::printf("imputed entries: RMS %.3f px against the noise-free truth\n", imputed_rms);
  EXPECT_LT(imputed_rms, 0.5);
}

TEST(SfmFactorization, MissingTracksWithoutNoiseAreExact) {
  Scene s = make_scene(15, 200, 25, 0.0, 0.25, 4);
  auto fac = factorize_rigid(s.W, s.visible);
  ASSERT_TRUE(fac.ok()) << fac.status().message();
  auto [err, mirror_err] = shape_errors(*fac, s.points);
  std::printf("noise-free, 25%% missing: relative shape error %.3g\n", err);
  EXPECT_LT(err, 1e-4);
}

TEST(SfmFactorization, TriangulateTrackPlacesALeftOutTrack) {
  // Factorize without the last 20 points, then place each of them, seen in 6 of the 15 frames,
  // under the cameras found: noise-free they land where the full factorization puts them.
  Scene s = make_scene(15, 220, 25, 0.0, 0.0, 8);
  auto full = factorize_rigid(s.W, s.visible);
  ASSERT_TRUE(full.ok()) << full.status().message();
  auto part = factorize_rigid(s.W.leftCols(200), s.visible.leftCols(200));
  ASSERT_TRUE(part.ok()) << part.status().message();
  // The two factorizations agree up to a similarity (and the reflection): find it on the 200.
  Eigen::MatrixXd a = part->points, b = full->points.topRows(200);
  if (similarity_aligned_error(a, b) > 1e-6) reflect_depth(*part);
  Eigen::Matrix4d T = Eigen::umeyama(part->points.transpose(), b.transpose(), true);
  double worst = 0;
  for (int j = 200; j < 220; ++j) {
    std::vector<bool> seen(15, false);
    for (int i = 0; i < 15; i += 1 + (j % 2)) seen[static_cast<size_t>(i)] = i < 12;  // 6 or 12 frames
    Eigen::Vector3d p;
    double rms = -1;
    ASSERT_TRUE(triangulate_track(*part, s.W.col(j), seen, 0.05, p, &rms));
    EXPECT_LT(rms, 1e-6);
    Eigen::Vector3d q = T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>();
    worst = std::max(worst, (q - full->points.row(j).transpose()).norm());
  }
  std::printf("20 tracks placed afterwards: largest distance to the full factorization's point %.3g\n", worst);
  EXPECT_LT(worst, 1e-5);
  // Frames that do not turn away from each other do not fix the depth: refused, point untouched.
  std::vector<bool> only_reference(15, false);
  only_reference[0] = only_reference[1] = only_reference[2] = true;
  Factorization still = *part;
  for (int i = 0; i < 15; ++i) still.cameras.middleRows<2>(2 * i) = part->cameras.middleRows<2>(0);
  Eigen::Vector3d untouched(1, 2, 3);
  EXPECT_FALSE(triangulate_track(still, s.W.col(210), only_reference, 0.05, untouched));
  EXPECT_EQ(untouched, Eigen::Vector3d(1, 2, 3));
  // Fewer than three frames, or a visibility of the wrong length: refused.
  std::vector<bool> two(15, false);
  two[0] = two[5] = true;
  EXPECT_FALSE(triangulate_track(*part, s.W.col(210), two, 0.05, untouched));
  EXPECT_FALSE(triangulate_track(*part, s.W.col(210), std::vector<bool>(14, true), 0.05, untouched));
}

TEST(SfmFactorization, ReflectDepthKeepsEveryProjection) {
  Scene s = make_scene(8, 100, 20, 0.2, 0.0, 5);
  auto fac = factorize_rigid(s.W, s.visible);
  ASSERT_TRUE(fac.ok());
  Factorization mirrored = *fac;
  reflect_depth(mirrored);
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j < 100; j += 7)
      EXPECT_LT((reprojection_residual(*fac, s.W, i, j) - reprojection_residual(mirrored, s.W, i, j)).norm(), 1e-9);
  EXPECT_NEAR(mirrored.points(3, 2), -fac->points(3, 2), 1e-12);
}

TEST(SfmFactorization, NoRotationIsRefused) {
  // Only in-plane motion: every view is a similarity of the first, so there is no depth.
  Scene s = make_scene(10, 100, 0, 0.0, 0.0, 6);
  auto fac = factorize_rigid(s.W, s.visible);
  if (fac.ok()) {
    // Numerically the upgrade may "succeed" on noise; then it must report no rotation.
    EXPECT_LT(fac->max_rotation_deg, 1.0);
    EXPECT_LT(fac->singular_ratio, 1e-6);
  } else {
    EXPECT_NE(fac.status().message().find("degenerate"), std::string::npos) << fac.status().message();
  }
}

TEST(SfmFactorization, BadInputsAreErrors) {
  Scene s = make_scene(5, 20, 20, 0.0, 0.0, 7);
  EXPECT_FALSE(factorize_rigid(s.W.topRows(4), s.visible).ok());  // size mismatch
  EXPECT_FALSE(factorize_rigid(s.W.topRows(4), s.visible.topRows(2)).ok());  // two frames
  MatrixXb vis = s.visible;
  vis(0, 3) = false;  // the reference must see every point
  auto r = factorize_rigid(s.W, vis);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("reference"), std::string::npos);
  vis = s.visible;
  for (int i = 1; i < 5; ++i) vis(i, 2) = false;  // seen only once
  EXPECT_FALSE(factorize_rigid(s.W, vis).ok());
}

}  // namespace
}  // namespace facexfer::sfm
