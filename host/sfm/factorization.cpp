#include "host/sfm/factorization.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace facexfer::sfm {

namespace {

using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;

// The 6 coefficients of a^T L b for symmetric L = [l0 l1 l2; l1 l3 l4; l2 l4 l5].
Eigen::Matrix<double, 1, 6> sym_coeffs(const Vector3d& a, const Vector3d& b) {
  Eigen::Matrix<double, 1, 6> g;
  g << a(0) * b(0), a(0) * b(1) + a(1) * b(0), a(0) * b(2) + a(2) * b(0), a(1) * b(1),
      a(1) * b(2) + a(2) * b(1), a(2) * b(2);
  return g;
}

// Nearest s * (two orthonormal rows) to the 2x3 matrix P (Frobenius), via its SVD.
Eigen::Matrix<double, 2, 3> nearest_scaled_orthographic(const Eigen::Matrix<double, 2, 3>& P, double* scale) {
  // Dynamic-size SVD: GCC 12 reports false "maybe uninitialized" inside the fixed-size one.
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Eigen::MatrixXd(P), Eigen::ComputeThinU | Eigen::ComputeThinV);
  double s = 0.5 * svd.singularValues().sum();
  if (scale) *scale = s;
  return s * svd.matrixU() * svd.matrixV().transpose();
}

double residual_rms(const MatrixXd& W, const MatrixXb& vis, const MatrixXd& M, const VectorXd& t,
                    const MatrixXd& S) {
  double sum = 0;
  int64_t count = 0;
  const int64_t f = vis.rows(), n = vis.cols();
  for (int64_t i = 0; i < f; ++i)
    for (int64_t j = 0; j < n; ++j) {
      if (!vis(i, j)) continue;
      for (int r = 0; r < 2; ++r) {
        double e = W(2 * i + r, j) - M.row(2 * i + r).dot(S.row(j)) - t(2 * i + r);
        sum += e * e;
      }
      count += 2;
    }
  return count ? std::sqrt(sum / static_cast<double>(count)) : 0.0;
}

// Points from fixed cameras: per point, least squares over its visible frames.
Status solve_points(const MatrixXd& W, const MatrixXb& vis, const MatrixXd& M, const VectorXd& t, MatrixXd& S) {
  const int64_t f = vis.rows(), n = vis.cols();
  for (int64_t j = 0; j < n; ++j) {
    Matrix3d A = Matrix3d::Zero();
    Vector3d b = Vector3d::Zero();
    for (int64_t i = 0; i < f; ++i) {
      if (!vis(i, j)) continue;
      for (int r = 0; r < 2; ++r) {
        Vector3d m = M.row(2 * i + r).transpose();
        A += m * m.transpose();
        b += m * (W(2 * i + r, j) - t(2 * i + r));
      }
    }
    Eigen::LDLT<Matrix3d> ldlt(A);
    if (ldlt.info() != Eigen::Success || std::abs(A.determinant()) < 1e-12 * std::pow(A.trace() + 1e-300, 3))
      return error("point " + std::to_string(j) + " is not constrained in depth by its visible frames");
    S.row(j) = ldlt.solve(b).transpose();
  }
  return ok_status();
}

// Unconstrained affine cameras (and translations) from fixed points.
Status solve_cameras(const MatrixXd& W, const MatrixXb& vis, const MatrixXd& S, MatrixXd& M, VectorXd& t) {
  const int64_t f = vis.rows(), n = vis.cols();
  for (int64_t i = 0; i < f; ++i) {
    Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
    Eigen::Matrix<double, 4, 2> b = Eigen::Matrix<double, 4, 2>::Zero();
    for (int64_t j = 0; j < n; ++j) {
      if (!vis(i, j)) continue;
      Eigen::Vector4d s(S(j, 0), S(j, 1), S(j, 2), 1.0);
      A += s * s.transpose();
      b.col(0) += s * W(2 * i, j);
      b.col(1) += s * W(2 * i + 1, j);
    }
    Eigen::LDLT<Eigen::Matrix4d> ldlt(A);
    if (ldlt.info() != Eigen::Success) return error("frame " + std::to_string(i) + " has a singular camera system");
    Eigen::Matrix<double, 4, 2> x = ldlt.solve(b);
    for (int r = 0; r < 2; ++r) {
      M.row(2 * i + r) = x.col(r).head<3>().transpose();
      t(2 * i + r) = x(3, r);
    }
  }
  return ok_status();
}

}  // namespace

Result<Factorization> factorize_rigid(const MatrixXd& W, const MatrixXb& visible, const FactorizationOptions& options) {
  const int64_t f = visible.rows(), n = visible.cols();
  if (W.rows() != 2 * f || W.cols() != n)
    return error("factorization: W is " + std::to_string(W.rows()) + " x " + std::to_string(W.cols()) +
                 " but the visibility mask says " + std::to_string(f) + " frames x " + std::to_string(n) + " points");
  if (f < 3) return error("factorization needs at least 3 frames, got " + std::to_string(f));
  if (n < 4) return error("factorization needs at least 4 points, got " + std::to_string(n));
  if (!W.allFinite()) {
    // Only visible entries must be finite; missing ones may hold anything (NaN included).
    for (int64_t i = 0; i < f; ++i)
      for (int64_t j = 0; j < n; ++j)
        if (visible(i, j) && !(std::isfinite(W(2 * i, j)) && std::isfinite(W(2 * i + 1, j))))
          return error("factorization: a visible entry of W is not finite (frame " + std::to_string(i) + ", point " +
                       std::to_string(j) + ")");
  }
  for (int64_t j = 0; j < n; ++j)
    if (!visible(0, j)) return error("factorization: the reference frame 0 must see every point (point " + std::to_string(j) + " is missing)");
  for (int64_t i = 0; i < f; ++i)
    if (visible.row(i).count() < 4)
      return error("factorization: frame " + std::to_string(i) + " sees fewer than 4 points");
  for (int64_t j = 0; j < n; ++j)
    if (visible.col(j).count() < 2)
      return error("factorization: point " + std::to_string(j) + " is seen in fewer than 2 frames");

  // 1. Fill the missing entries with each row's mean over its visible entries, centre, rank-3 SVD
  //    (through the 2f x 2f Gram matrix: f is small, n is large).
  MatrixXd Wf = W;
  VectorXd t(2 * f);
  bool any_missing = false;
  for (int64_t i = 0; i < f; ++i) {
    for (int r = 0; r < 2; ++r) {
      double sum = 0;
      int64_t c = 0;
      for (int64_t j = 0; j < n; ++j)
        if (visible(i, j)) sum += W(2 * i + r, j), ++c;
      double mean = sum / static_cast<double>(c);
      t(2 * i + r) = mean;
      for (int64_t j = 0; j < n; ++j)
        if (!visible(i, j)) Wf(2 * i + r, j) = mean, any_missing = true;
    }
  }
  MatrixXd Wc = Wf.colwise() - t;
  Eigen::SelfAdjointEigenSolver<MatrixXd> gram(Wc * Wc.transpose());
  if (gram.info() != Eigen::Success) return error("factorization: eigen-decomposition of W W^T failed");
  // Eigenvalues ascending: the top three are at the end.
  const int64_t m = 2 * f;
  VectorXd ev = gram.eigenvalues();
  if (!(ev(m - 3) > 1e-12 * ev(m - 1)))
    return error("factorization: W has rank < 3, degenerate (no rotation out of the image plane, or static tracks)");
  Factorization out;
  out.singular_ratio = std::sqrt(std::max(ev(m - 3), 0.0) / ev(m - 2));
  MatrixXd U3 = gram.eigenvectors().rightCols<3>();
  Vector3d sq = ev.tail<3>().cwiseSqrt().cwiseSqrt();  // sigma^(1/2)
  MatrixXd M = U3 * sq.asDiagonal();
  MatrixXd S = (Wc.transpose() * U3) * sq.cwiseInverse().asDiagonal();

  // 2. Low-rank imputation: alternating least squares on the visible entries only.
  if (any_missing) {
    double prev = residual_rms(W, visible, M, t, S);
    for (int it = 0; it < options.affine_iterations; ++it) {
      FX_RETURN_IF_ERROR(solve_cameras(W, visible, S, M, t));
      FX_RETURN_IF_ERROR(solve_points(W, visible, M, t, S));
      double cur = residual_rms(W, visible, M, t, S);
      if (std::abs(prev - cur) <= 1e-7 * std::max(prev, 1e-12)) break;
      prev = cur;
    }
  }

  // 3. Metric upgrade: find L = Q Q^T with, for each frame's rows a, b: a L a = b L b, a L b = 0
  //    (weak perspective: each frame may have its own scale). Homogeneous least squares.
  MatrixXd A(2 * f, 6);
  for (int64_t i = 0; i < f; ++i) {
    Vector3d a = M.row(2 * i).transpose(), b = M.row(2 * i + 1).transpose();
    A.row(2 * i) = sym_coeffs(a, a) - sym_coeffs(b, b);
    A.row(2 * i + 1) = sym_coeffs(a, b);
  }
  Eigen::JacobiSVD<MatrixXd> asvd(A, Eigen::ComputeFullV);
  Eigen::Matrix<double, 6, 1> l = asvd.matrixV().col(5);
  const VectorXd& asv = asvd.singularValues();
  // A second (near) null vector means the constraints do not pin L down: the views are related by
  // rotations about the viewing axis only, and the depth is unknown.
  if (asv(4) < 1e-9 * asv(0))
    return error("factorization: the metric upgrade is degenerate (too little rotation between the views)");
  Matrix3d L;
  L << l(0), l(1), l(2), l(1), l(3), l(4), l(2), l(4), l(5);
  {
    Vector3d a0 = M.row(0).transpose(), b0 = M.row(1).transpose();
    double norm0 = 0.5 * (a0.dot(L * a0) + b0.dot(L * b0));
    if (norm0 == 0 || !std::isfinite(norm0)) return error("factorization: the metric upgrade failed (reference scale 0)");
    L /= norm0;  // frame 0 gets scale 1 (and L the right sign)
  }
  Eigen::SelfAdjointEigenSolver<Matrix3d> les(L);
  Vector3d lev = les.eigenvalues();
  // Noise can leave L slightly indefinite: clamp to the nearest positive definite matrix.
  if (lev(2) <= 0) return error("factorization: the metric upgrade found no positive solution (degenerate motion)");
  for (int k = 0; k < 3; ++k) lev(k) = std::max(lev(k), 1e-6 * lev(2));
  Matrix3d Q = les.eigenvectors() * lev.cwiseSqrt().asDiagonal();
  M = M * Q;
  S = S * Q.inverse().transpose();

  // 4. Rotate into frame 0's camera: its rows become (1 0 0), (0 1 0).
  {
    double s0 = 1;
    Eigen::Matrix<double, 2, 3> P0 = nearest_scaled_orthographic(M.topRows<2>(), &s0);
    Matrix3d R;
    R.row(0) = P0.row(0) / s0;
    R.row(1) = P0.row(1) / s0;
    R.row(2) = R.row(0).cross(R.row(1));
    M = M * R.transpose() / s0;
    S = S * R.transpose() * s0;
  }

  // 5. Rigid refinement: scaled orthographic cameras, frame 0 fixed (the gauge), points re-solved.
  out.scales = VectorXd::Ones(f);
  for (int it = 0; it < options.rigid_iterations + 1; ++it) {
    if (it > 0) FX_RETURN_IF_ERROR(solve_cameras(W, visible, S, M, t));
    for (int64_t i = 0; i < f; ++i) {
      Eigen::Matrix<double, 2, 3> P = M.middleRows<2>(2 * i);
      double s = 1;
      P = nearest_scaled_orthographic(P, &s);
      if (i == 0) {
        P << 1, 0, 0, 0, 1, 0;
        s = 1;
      }
      M.middleRows<2>(2 * i) = P;
      out.scales(i) = s;
    }
    if (it > 0) {
      // Translations that go with the projected cameras.
      for (int64_t i = 0; i < f; ++i)
        for (int r = 0; r < 2; ++r) {
          double sum = 0;
          int64_t c = 0;
          for (int64_t j = 0; j < n; ++j)
            if (visible(i, j)) sum += W(2 * i + r, j) - M.row(2 * i + r).dot(S.row(j)), ++c;
          t(2 * i + r) = sum / static_cast<double>(c);
        }
    }
    // A point that no camera constrains in depth means the views do not rotate enough.
    FX_RETURN_IF_ERROR(solve_points(W, visible, M, t, S).with_context("factorization: degenerate motion"));
  }

  out.cameras = M;
  out.translation = t;
  out.points = S;
  out.rms = residual_rms(W, visible, M, t, S);
  for (int64_t i = 1; i < f; ++i) {
    Vector3d r1 = M.row(2 * i).transpose(), r2 = M.row(2 * i + 1).transpose();
    Vector3d dir = r1.cross(r2).normalized();
    double ang = std::acos(std::clamp(std::abs(dir(2)), 0.0, 1.0)) * 180.0 / std::numbers::pi;
    out.max_rotation_deg = std::max(out.max_rotation_deg, ang);
  }
  if (!out.points.allFinite() || !out.cameras.allFinite()) return error("factorization: the solution is not finite");
  return out;
}

void reflect_depth(Factorization& f) {
  f.points.col(2) *= -1;
  f.cameras.col(2) *= -1;
}

bool triangulate_track(const Factorization& f, const Eigen::VectorXd& w, const std::vector<bool>& visible,
                       double min_depth_ratio, Eigen::Vector3d& point, double* rms) {
  const auto nf = static_cast<int>(f.cameras.rows() / 2);
  if (static_cast<int>(visible.size()) != nf || w.size() != 2 * nf) return false;
  int seen = 0;
  for (bool v : visible) seen += v ? 1 : 0;
  if (seen < 3) return false;
  MatrixXd A(2 * seen, 3);
  Eigen::VectorXd b(2 * seen);
  int r = 0;
  for (int i = 0; i < nf; ++i) {
    if (!visible[static_cast<size_t>(i)]) continue;
    A.middleRows<2>(2 * r) = f.cameras.middleRows<2>(2 * i);
    b.segment<2>(2 * r) = w.segment<2>(2 * i) - f.translation.segment<2>(2 * i);
    ++r;
  }
  Eigen::JacobiSVD<MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::Vector3d sv = svd.singularValues();
  if (!(sv(2) >= min_depth_ratio * sv(0))) return false;
  point = svd.solve(b);
  if (rms) *rms = std::sqrt((A * point - b).squaredNorm() / seen);
  return true;
}

Eigen::Vector2d reprojection_residual(const Factorization& f, const MatrixXd& W, int frame, int point) {
  Eigen::Vector2d p = f.cameras.middleRows<2>(2 * frame) * f.points.row(point).transpose() +
                      f.translation.segment<2>(2 * frame);
  return Eigen::Vector2d(W(2 * frame, point), W(2 * frame + 1, point)) - p;
}

double similarity_aligned_error(const MatrixXd& a, const MatrixXd& b, MatrixXd* aligned) {
  Eigen::Matrix4d T = Eigen::umeyama(a.transpose(), b.transpose(), true);
  MatrixXd A = ((T.topLeftCorner<3, 3>() * a.transpose()).colwise() + T.topRightCorner<3, 1>()).transpose();
  Eigen::RowVector3d c = b.colwise().mean();
  double spread = std::sqrt((b.rowwise() - c).rowwise().squaredNorm().mean());
  double err = std::sqrt((A - b).rowwise().squaredNorm().mean());
  if (aligned) *aligned = A;
  return spread > 0 ? err / spread : err;
}

}  // namespace facexfer::sfm
