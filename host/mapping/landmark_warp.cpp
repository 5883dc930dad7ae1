#include "host/mapping/landmark_warp.h"

#include <Eigen/Dense>
#include <atomic>
#include <cmath>
#include <string>

#include "cpu_reference/parallel.h"

namespace facexfer::mapping {

namespace {
// The per-centre temporaries of one evaluation on the stack: a heap array per temporary cost as
// much as the arithmetic (68 centres). fit_thin_plate refuses more centres than this.
constexpr int kMaxCentres = 128;
using CentreArray = Eigen::Array<double, Eigen::Dynamic, 1, 0, kMaxCentres, 1>;
}  // namespace

Eigen::Vector3d ThinPlate::apply(const Eigen::Vector3d& p) const {
  const CentreArray r = ((p.x() - cx).square() + (p.y() - cy).square() + (p.z() - cz).square()).sqrt();
  return (c + p.transpose() * M).transpose() + Eigen::Vector3d((r * wx).sum(), (r * wy).sum(), (r * wz).sum());
}

Eigen::Vector3d ThinPlate::apply(const Eigen::Vector3d& p, Eigen::Matrix3d* J) const {
  const CentreArray dx = p.x() - cx, dy = p.y() - cy, dz = p.z() - cz;
  const CentreArray r = (dx.square() + dy.square() + dz.square()).sqrt();
  const CentreArray inv = (r > 0).select(r.inverse(), 0.0);
  const CentreArray* d[3] = {&dx, &dy, &dz};
  const Eigen::ArrayXd* w[3] = {&wx, &wy, &wz};
  for (int j = 0; j < 3; ++j) {
    const CentreArray u = *d[j] * inv;  // d |p - a_i| / d p_j
    for (int k = 0; k < 3; ++k) (*J)(k, j) = M(j, k) + (*w[k] * u).sum();
  }
  return (c + p.transpose() * M).transpose() + Eigen::Vector3d((r * wx).sum(), (r * wy).sum(), (r * wz).sum());
}

Result<ThinPlate> fit_thin_plate(const MatrixX3f& a_in, const MatrixX3f& b_in) {
  // Coincident points (a closed mouth's upper and lower inner lip landmarks can be one surface
  // point) would make the system singular: the first of them is kept.
  const double spread = (a_in.colwise().maxCoeff() - a_in.colwise().minCoeff()).cast<double>().norm();
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < a_in.rows(); ++i) {
    bool dup = false;
    for (Eigen::Index j : keep) dup = dup || (a_in.row(i) - a_in.row(j)).cast<double>().norm() <= 1e-6 * spread;
    if (!dup) keep.push_back(i);
  }
  const auto n = static_cast<Eigen::Index>(keep.size());
  if (n < 4) return error("the landmarks are degenerate (fewer than 4 distinct points): no thin-plate warp");
  if (n > kMaxCentres) return error("more than " + std::to_string(kMaxCentres) + " landmarks: no thin-plate warp");
  Eigen::MatrixX3d a(n, 3), b(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    a.row(i) = a_in.row(keep[size_t(i)]).cast<double>();
    b.row(i) = b_in.row(keep[size_t(i)]).cast<double>();
  }
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + 4, n + 4), rhs = Eigen::MatrixXd::Zero(n + 4, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) K(i, j) = (a.row(i) - a.row(j)).norm();
    K(i, n) = K(n, i) = 1;
    for (int k = 0; k < 3; ++k) K(i, n + 1 + k) = K(n + 1 + k, i) = a(i, k);
    rhs.row(i) = b.row(i);
  }
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(K);
  if (!lu.isInvertible()) return error("the landmarks are degenerate (coplanar or repeated): no thin-plate warp");
  const Eigen::MatrixXd W = lu.solve(rhs);
  ThinPlate t;
  t.cx = a.col(0);
  t.cy = a.col(1);
  t.cz = a.col(2);
  t.wx = W.col(0).head(n);
  t.wy = W.col(1).head(n);
  t.wz = W.col(2).head(n);
  t.c = W.row(n);
  t.M = W.bottomRows(3);
  return t;
}

Similarity symmetric_similarity(const MatrixX3f& a_in, const MatrixX3f& b_in) {
  const Eigen::MatrixX3d a = a_in.cast<double>(), b = b_in.cast<double>();
  const Eigen::RowVector3d ca = a.colwise().mean(), cb = b.colwise().mean();
  const Eigen::MatrixX3d a0 = a.rowwise() - ca, b0 = b.rowwise() - cb;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(b0.transpose() * a0, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  Similarity sim;
  sim.rotation = svd.matrixU() * D * svd.matrixV().transpose();
  const double sa = a0.squaredNorm(), sb = b0.squaredNorm();
  sim.scale = sa > 0 ? std::sqrt(sb / sa) : 1;
  sim.translation = cb.transpose() - sim.scale * sim.rotation * ca.transpose();
  return sim;
}

Result<LandmarkWarp> LandmarkWarp::one_way(const MatrixX3f& source_landmarks, const MatrixX3f& target_landmarks) {
  LandmarkWarp w;
  FX_ASSIGN_OR_RETURN(w.direct_, fit_thin_plate(target_landmarks, source_landmarks));
  return w;
}

Result<LandmarkWarp> LandmarkWarp::inverse_consistent(const MatrixX3f& source_landmarks,
                                                      const MatrixX3f& target_landmarks) {
  FX_ASSIGN_OR_RETURN(LandmarkWarp w, one_way(source_landmarks, target_landmarks));
  const MatrixX3f mid =
      0.5f * (source_landmarks + symmetric_similarity(target_landmarks, source_landmarks).apply(target_landmarks));
  FX_ASSIGN_OR_RETURN(w.to_mid_, fit_thin_plate(target_landmarks, mid));
  FX_ASSIGN_OR_RETURN(w.source_to_mid_, fit_thin_plate(source_landmarks, mid));
  w.midway_ = true;
  const double spread =
      (source_landmarks.colwise().maxCoeff() - source_landmarks.colwise().minCoeff()).cast<double>().norm();
  // 1e-9 of the face: far below float's resolution of the result, yet well above the double
  // rounding of a 68-term sum.
  w.tolerance_ = 1e-9 * spread;
  return w;
}

Eigen::Vector3d LandmarkWarp::apply(const Eigen::Vector3d& p, bool* converged) const {
  *converged = true;
  const Eigen::Vector3d start = direct_.apply(p);
  if (!midway_) return start;
  // Solve source_to_mid(x) = y from the one-way spline's answer, which is within a millimetre
  // or so on a face: Newton's method converges in 2-4 steps. A step that does not lower the
  // residual is halved (a fold of the spline far outside the landmarks could otherwise throw
  // the iterate away).
  const Eigen::Vector3d y = to_mid_.apply(p);
  Eigen::Vector3d x = start;
  Eigen::Matrix3d J;
  Eigen::Vector3d r = source_to_mid_.apply(x, &J) - y;
  double rn = r.norm();
  for (int it = 0; it < 30 && rn > tolerance_; ++it) {
    const Eigen::Vector3d step = J.partialPivLu().solve(r);
    if (!step.allFinite()) break;
    bool lowered = false;
    double t = 1;
    for (int half = 0; half < 20 && !lowered; ++half, t *= 0.5) {
      Eigen::Matrix3d Jn;
      const Eigen::Vector3d xn = x - t * step;
      const Eigen::Vector3d rn_vec = source_to_mid_.apply(xn, &Jn) - y;
      if (rn_vec.norm() < rn) {
        x = xn;
        r = rn_vec;
        rn = r.norm();
        J = Jn;
        lowered = true;
      }
    }
    if (!lowered) break;
  }
  if (rn > tolerance_ || !x.allFinite()) {
    *converged = false;
    return start;
  }
  return x;
}

Eigen::Vector3d LandmarkWarp::apply(const Eigen::Vector3d& target_point) const {
  bool converged = false;
  return apply(target_point, &converged);
}

int64_t LandmarkWarp::apply_all(MatrixX3f& points) const {
  std::atomic<int64_t> fallbacks{0};
  ref::parallel_for(points.rows(), 256, [&](int64_t first, int64_t last) {
    int64_t mine = 0;
    for (int64_t v = first; v < last; ++v) {
      bool converged = false;
      points.row(v) = apply(points.row(v).transpose().cast<double>(), &converged).transpose().cast<float>();
      mine += converged ? 0 : 1;
    }
    fallbacks += mine;
  });
  return fallbacks;
}

}  // namespace facexfer::mapping
