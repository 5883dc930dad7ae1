// How a target point is carried into the source by the two faces' landmarks before the
// projection takes its closest source point (build_mapping's Carry::kThinPlate and
// kThinPlateDirect; DESIGN §3).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "host/core/status.h"
#include "host/mapping/canonical.h"
#include "host/mesh/mesh.h"

namespace facexfer::mapping {

// The 3D thin-plate (biharmonic, phi(r) = r) interpolant taking points a_i onto b_i exactly
// (coincident a_i: the first one's b_i):
// f(p) = c + M p + sum_i w_i |p - a_i|, with sum w_i = 0 and sum w_i a_i^T = 0.
struct ThinPlate {
  // The centres and weights by coordinate (column k of the #centres x 3 matrices), so that the
  // sums over the centres run as vector loops: the carry evaluates the spline ~10 times a point.
  Eigen::ArrayXd cx, cy, cz;
  Eigen::ArrayXd wx, wy, wz;
  Eigen::RowVector3d c = Eigen::RowVector3d::Zero();
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();  // row k: d f / d p_k (the affine part)
  Eigen::Vector3d apply(const Eigen::Vector3d& p) const;
  // f(p), and in *J its derivative d f_k / d p_j (row k, column j), from one pass over the
  // centres. At a centre the kernel's gradient is taken as zero.
  Eigen::Vector3d apply(const Eigen::Vector3d& p, Eigen::Matrix3d* J) const;
};

// Errors: fewer than 4 distinct points, all of them coplanar, or more than 128 (the carry's
// stack arrays).
Result<ThinPlate> fit_thin_plate(const MatrixX3f& a, const MatrixX3f& b);

// The similarity that takes landmark set a onto b (both #n x 3) and whose inverse is the one that
// takes b onto a: rotation by Kabsch, scale the ratio of the sets' RMS spreads about their
// centroids (Umeyama's least-squares scale is not symmetric), translation by the centroids.
Similarity symmetric_similarity(const MatrixX3f& a, const MatrixX3f& b);

// Target mesh -> source mesh coordinates through the landmark pairs (both #68 x 3 in their own
// mesh's units).
//
// Inverse consistent (the default, Carry::kThinPlate): the midway landmarks
// m_i = (s_i + sigma(t_i)) / 2 (sigma: symmetric_similarity(target, source)) and two thin plates,
// F_t taking the target landmarks onto them and F_s the source's; a point goes
// p -> F_s^-1(F_t(p)), F_s inverted by Newton's method. With source and target swapped the
// construction gives exactly the inverse map (sigma becomes sigma^-1, the midway set
// sigma^-1(m), and a thin plate's output follows an affine map of its targets), so carrying a
// face to another and back returns every point to its place, up to the projection; the one-way
// spline does not (sampled over each shared head and back through ICT FaceKit's landmarks, a
// point comes back off by 0.2-8 % of the face's landmark spread on average; the inverse-consistent
// carry, by 5e-8 at worst: tests/mapping/landmark_warp_test.cpp).
//
// One way (Carry::kThinPlateDirect): the thin plate taking the target landmarks onto the source's.
//
// Both are exact at the landmarks. A coincident pair (a closed mouth's inner lips) on the target
// goes to the first's source landmark; on the source, with the target's pair apart, the second
// target landmark lands beside the shared point, not on it.
class LandmarkWarp {
 public:
  // Errors: degenerate landmarks (fit_thin_plate).
  static Result<LandmarkWarp> inverse_consistent(const MatrixX3f& source_landmarks, const MatrixX3f& target_landmarks);
  static Result<LandmarkWarp> one_way(const MatrixX3f& source_landmarks, const MatrixX3f& target_landmarks);

  Eigen::Vector3d apply(const Eigen::Vector3d& target_point) const;
  // Every row of `points`, in place (threads over the rows). Returns how many points took the
  // one-way spline because Newton's method did not converge for them (none on the shared
  // meshes; counted so that a report can say so).
  int64_t apply_all(MatrixX3f& points) const;

 private:
  Eigen::Vector3d apply(const Eigen::Vector3d& p, bool* converged) const;
  ThinPlate direct_;               // target landmarks -> source landmarks (also Newton's start)
  bool midway_ = false;
  ThinPlate to_mid_, source_to_mid_;
  double tolerance_ = 0;           // Newton's residual bound, source units
};

}  // namespace facexfer::mapping
