#include "host/eval/metrics.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace facexfer::eval {

double e3d_percent(const MatrixX3f& X, const MatrixX3f& T) {
  double s = 0;
  for (Eigen::Index i = 0; i < X.rows(); ++i)
    s += (X.row(i) - T.row(i)).cast<double>().norm() / T.row(i).cast<double>().norm();
  return X.rows() ? 100.0 * s / double(X.rows()) : 0.0;
}

double e_disp_percent(const MatrixX3f& X, const MatrixX3f& T, const MatrixX3f& T0) {
  double num = 0, den = 0;
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    num += (X.row(i) - T.row(i)).cast<double>().norm();
    den += (T.row(i) - T0.row(i)).cast<double>().norm();
  }
  if (den == 0) return num == 0 ? 0.0 : INFINITY;
  return 100.0 * num / den;
}

std::vector<float> distances(const MatrixX3f& X, const MatrixX3f& T) {
  std::vector<float> d(X.rows());
  for (Eigen::Index i = 0; i < X.rows(); ++i) d[i] = (X.row(i) - T.row(i)).norm();
  return d;
}

ErrorStats stats(std::vector<float> v) {
  ErrorStats s;
  if (v.empty()) return s;
  double sum = 0;
  for (float x : v) sum += x;
  s.mean = sum / double(v.size());
  std::sort(v.begin(), v.end());
  s.p95 = v[std::min(v.size() - 1, static_cast<size_t>(0.95 * double(v.size())))];
  s.max = v.back();
  return s;
}

MatrixX3f procrustes_align(const MatrixX3f& X, const MatrixX3f& T, bool with_scale) {
  Eigen::Matrix3Xd src = X.cast<double>().transpose(), dst = T.cast<double>().transpose();
  Eigen::Matrix4d M = Eigen::umeyama(src, dst, with_scale);
  Eigen::Matrix3Xd out = (M.topLeftCorner<3, 3>() * src).colwise() + M.topRightCorner<3, 1>();
  return out.transpose().cast<float>();
}

const std::vector<Expression>& paper_expressions() {
  static const std::vector<Expression> e = {
      {"surprise", {{"browInnerUp_L", 1}, {"browInnerUp_R", 1}, {"browOuterUp_L", 1}, {"browOuterUp_R", 1},
                    {"eyeWide_L", 1}, {"eyeWide_R", 1}, {"jawOpen", 0.5f}}},
      {"kiss", {{"mouthPucker", 1}}},
      {"pain", {{"browDown_L", 1}, {"browDown_R", 1}, {"eyeSquint_L", 1}, {"eyeSquint_R", 1}, {"noseSneer_L", 1},
                {"noseSneer_R", 1}, {"mouthStretch_L", 0.6f}, {"mouthStretch_R", 0.6f}}},
      {"angry", {{"browDown_L", 1}, {"browDown_R", 1}, {"noseSneer_L", 0.5f}, {"noseSneer_R", 0.5f},
                 {"mouthPress_L", 1}, {"mouthPress_R", 1}}},
      {"sing", {{"jawOpen", 0.6f}, {"mouthFunnel", 0.6f}}},
      {"smile", {{"mouthSmile_L", 1}, {"mouthSmile_R", 1}, {"cheekSquint_L", 0.5f}, {"cheekSquint_R", 0.5f}}},
      {"sad", {{"browInnerUp_L", 1}, {"browInnerUp_R", 1}, {"mouthFrown_L", 1}, {"mouthFrown_R", 1},
               {"mouthShrugLower", 0.3f}}},
  };
  return e;
}

Result<MatrixX3f> compose(const Rig& rig, const Expression& e) {
  MatrixX3f d = MatrixX3f::Zero(rig.neutral.V.rows(), 3);
  for (const auto& [name, w] : e.weights) {
    auto it = std::find(rig.names.begin(), rig.names.end(), name);
    if (it == rig.names.end()) return error("expression '" + e.name + "' needs blendshape '" + name + "', not in the rig");
    d += w * rig.deltas[it - rig.names.begin()];
  }
  return d;
}

}  // namespace facexfer::eval
