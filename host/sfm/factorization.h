// Rigid structure from motion by factorization (Tomasi & Kanade 1992), with the weak-perspective
// (scaled orthographic) metric upgrade and low-rank imputation of missing tracks (DESIGN §2.5).
// Eigen only: no OpenCV, so it is tested on synthetic tracks without any video.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "host/core/status.h"

namespace facexfer::sfm {

using MatrixXb = Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic>;

struct FactorizationOptions {
  // Alternating least squares sweeps over the visible entries (the imputation: missing entries are
  // then whatever the rank-3 model predicts). Stops early when the RMS changes by < 1e-7 relative.
  int affine_iterations = 30;
  // Sweeps of the rigid refinement after the metric upgrade: each frame's camera is projected onto
  // s * (two orthonormal rows), then the points are re-solved (a small bundle adjustment).
  int rigid_iterations = 20;
};

// The result: W(2i, j) ~ cameras(2i, :) * points(j, :)^T + translation(2i), same for row 2i+1.
struct Factorization {
  Eigen::MatrixXd cameras;      // 2f x 3: frame i's rows 2i, 2i+1 = s_i * (r1_i, r2_i), r1 . r2 = 0
  Eigen::VectorXd translation;  // 2f
  Eigen::MatrixXd points;       // n x 3, in frame 0's camera coordinates: x, y as in frame 0's
                                // image (scale of frame 0 = 1, so units are frame-0 pixels), z
                                // along r1_0 x r2_0 (away from the camera for image axes x right,
                                // y down). The sign of z is the depth reflection that orthographic
                                // views cannot see: resolve it with reflect_depth().
  Eigen::VectorXd scales;       // f: s_i (s_0 = 1)
  double rms = 0;               // RMS of the residual over the visible entries (W units)
  double singular_ratio = 0;    // sigma_3 / sigma_2 of the centred, filled W: ~0 when the views
                                // carry no depth (no rotation out of the image plane)
  double max_rotation_deg = 0;  // largest angle between frame 0's viewing direction and another's
};

// Factorizes the measurement matrix.
//   W:       2f x n image positions; rows 2i and 2i+1 hold x and y of frame i (f >= 3, n >= 4).
//   visible: f x n; false marks a missing track entry (its W values are ignored). Each frame
//            needs >= 4 visible points and each point >= 2 visible frames; points with fewer
//            are an error (drop them before calling). Frame 0 is the reference: it must see
//            every point (its positions define the shape's x, y).
// Errors: sizes wrong, too few visible entries, a metric upgrade without a solution (degenerate
// motion).
Result<Factorization> factorize_rigid(const Eigen::MatrixXd& W, const MatrixXb& visible,
                                      const FactorizationOptions& options = {});

// The other member of the orthographic reflection pair: z -> -z for the points and the cameras'
// third column negated, so that every projection stays the same.
void reflect_depth(Factorization& f);

// One more track placed under the cameras of `f` (fixed): the 3D point minimising its squared
// reprojection residual over the frames where `visible` (f entries) is true, in the points' frame.
// For tracks seen in too few frames to take part in the factorization: they then cannot bend the
// cameras, and the shape gets their points anyway. Returns false (and leaves `point` alone) when
// the visible frames do not fix the depth: fewer than 3 of them, or a smallest singular value of
// the stacked camera rows below `min_depth_ratio` times the largest (the head hardly turns among
// them). `rms` (optional) receives the RMS residual over the visible frames (W units).
//   w: 2f, the track's W column (entries of invisible frames ignored).
bool triangulate_track(const Factorization& f, const Eigen::VectorXd& w, const std::vector<bool>& visible,
                       double min_depth_ratio, Eigen::Vector3d& point, double* rms = nullptr);

// Reprojection residual of point j in frame i (2-vector).
Eigen::Vector2d reprojection_residual(const Factorization& f, const Eigen::MatrixXd& W, int frame, int point);

// Similarity (Umeyama) alignment of `a` onto `b` (n x 3 each, rows corresponding, no reflection),
// and the RMS distance after it divided by the RMS distance of b's points from their centroid:
// the relative shape error "up to similarity". `aligned` (optional) receives the aligned a.
double similarity_aligned_error(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                Eigen::MatrixXd* aligned = nullptr);

}  // namespace facexfer::sfm
