#include "host/mapping/canonical.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "host/mapping/face_template.h"

namespace facexfer::mapping {

Eigen::Matrix4d Similarity::matrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = scale * rotation;
  m.topRightCorner<3, 1>() = translation;
  return m;
}

Similarity Similarity::inverse() const {
  Similarity inv;
  inv.scale = 1.0 / scale;
  inv.rotation = rotation.transpose();
  inv.translation = -inv.scale * (inv.rotation * translation);
  return inv;
}

MatrixX3f Similarity::apply(const MatrixX3f& points) const {
  const Eigen::Matrix3d a = scale * rotation;
  MatrixX3f out(points.rows(), 3);
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    out.row(i) = (a * points.row(i).transpose().cast<double>() + translation).cast<float>().transpose();
  return out;
}

Result<Similarity> canonical_frame(const MatrixX3f& landmarks) {
  if (landmarks.rows() != kNumLandmarks)
    return error("canonical frame: need " + std::to_string(kNumLandmarks) + " landmarks, got " +
                 std::to_string(landmarks.rows()));
  if (!landmarks.allFinite()) return error("canonical frame: landmark positions are not finite");
  const Eigen::Matrix3Xd src = landmarks.cast<double>().transpose();
  const Eigen::Matrix3Xd dst = template_landmarks().cast<double>().transpose();
  // The second singular value of the centred landmarks: zero when they lie on a line.
  const Eigen::Matrix3Xd centred = src.colwise() - src.rowwise().mean();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(centred * centred.transpose());
  const Eigen::Vector3d sv = svd.singularValues();
  if (!(sv(0) > 0) || sv(1) <= 1e-12 * sv(0)) return error("canonical frame: the landmarks span no area");
  const Eigen::Matrix4d m = Eigen::umeyama(src, dst, true);
  Similarity s;
  const Eigen::Matrix3d a = m.topLeftCorner<3, 3>();
  s.scale = std::cbrt(a.determinant());
  s.rotation = a / s.scale;
  s.translation = m.topRightCorner<3, 1>();
  if (!(s.scale > 0) || !std::isfinite(s.scale)) return error("canonical frame: degenerate alignment");
  return s;
}

}  // namespace facexfer::mapping
