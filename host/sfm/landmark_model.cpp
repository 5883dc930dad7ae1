#include "host/sfm/landmark_model.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace facexfer::sfm {

// ICT FaceKit (MIT, github.com/ICT-VGL/ICT-FaceKit): generic_neutral_mesh.obj at the vertices of
// vertex_indices.json "idx_to_landmark_verts", in that (iBUG 68) order. Copied as constants so
// that `facexfer reconstruct` needs no data folder; tests/sfm checks them against the files.
const std::array<Eigen::Vector3f, kNumLandmarks>& mean_face_landmarks_3d() {
  static const std::array<Eigen::Vector3f, kNumLandmarks> kPoints = {{
      {-7.36302f, 3.67627f, 3.65671f},  // 0
      {-7.2762f, 1.49107f, 3.92502f},  // 1
      {-6.93758f, -0.461395f, 4.53291f},  // 2
      {-6.55667f, -2.35635f, 5.17383f},  // 3
      {-5.72405f, -4.48679f, 6.12746f},  // 4
      {-4.3023f, -6.20722f, 7.34718f},  // 5
      {-3.05112f, -6.91235f, 8.771f},  // 6
      {-1.53686f, -7.25801f, 10.2709f},  // 7
      {0.0f, -7.5671f, 10.432f},  // 8
      {1.53686f, -7.25801f, 10.2709f},  // 9
      {3.05112f, -6.91235f, 8.771f},  // 10
      {4.3023f, -6.20722f, 7.34718f},  // 11
      {5.72405f, -4.48679f, 6.12746f},  // 12
      {6.55667f, -2.35635f, 5.17383f},  // 13
      {6.93758f, -0.461395f, 4.53291f},  // 14
      {7.2762f, 1.49107f, 3.92502f},  // 15
      {7.36302f, 3.67627f, 3.65671f},  // 16
      {-5.81543f, 5.19874f, 7.91038f},  // 17
      {-4.93265f, 5.97679f, 8.98888f},  // 18
      {-3.79325f, 6.25506f, 9.82752f},  // 19
      {-2.41454f, 6.19166f, 10.4817f},  // 20
      {-1.17186f, 5.90834f, 10.7279f},  // 21
      {1.17186f, 5.90834f, 10.7279f},  // 22
      {2.41454f, 6.19166f, 10.4817f},  // 23
      {3.79325f, 6.25506f, 9.82752f},  // 24
      {4.93265f, 5.97679f, 8.98888f},  // 25
      {5.81543f, 5.19874f, 7.91038f},  // 26
      {0.0f, 3.74104f, 10.7344f},  // 27
      {0.0f, 2.63431f, 11.5179f},  // 28
      {0.0f, 1.61155f, 12.306f},  // 29
      {0.0f, 0.405942f, 13.0691f},  // 30
      {-1.25309f, -1.14472f, 10.8712f},  // 31
      {-0.602438f, -1.13765f, 11.4192f},  // 32
      {0.0f, -1.20332f, 11.5657f},  // 33
      {0.602438f, -1.13765f, 11.4192f},  // 34
      {1.25309f, -1.14472f, 10.8712f},  // 35
      {-4.45898f, 3.4321f, 8.60292f},  // 36
      {-3.86913f, 3.87473f, 9.36266f},  // 37
      {-2.78133f, 3.93608f, 9.53141f},  // 38
      {-1.84379f, 3.25192f, 9.19574f},  // 39
      {-2.72923f, 3.08473f, 9.41395f},  // 40
      {-3.85603f, 3.07165f, 9.22872f},  // 41
      {1.84411f, 3.25239f, 9.19552f},  // 42
      {2.78133f, 3.93608f, 9.53141f},  // 43
      {3.86913f, 3.87473f, 9.36266f},  // 44
      {4.45898f, 3.4321f, 8.60292f},  // 45
      {3.85603f, 3.07165f, 9.22872f},  // 46
      {2.72923f, 3.08473f, 9.41395f},  // 47
      {-2.53489f, -3.51957f, 10.1875f},  // 48
      {-1.70206f, -2.77681f, 11.221f},  // 49
      {-0.72822f, -2.4223f, 11.7294f},  // 50
      {0.0f, -2.48251f, 11.8387f},  // 51
      {0.72822f, -2.4223f, 11.7294f},  // 52
      {1.70206f, -2.77681f, 11.221f},  // 53
      {2.53489f, -3.51957f, 10.1875f},  // 54
      {1.80084f, -4.0565f, 10.8984f},  // 55
      {1.03429f, -4.30231f, 11.3885f},  // 56
      {0.0f, -4.37695f, 11.5492f},  // 57
      {-1.03429f, -4.30231f, 11.3885f},  // 58
      {-1.80084f, -4.0565f, 10.8984f},  // 59
      {-2.20919f, -3.49007f, 10.1277f},  // 60
      {-0.996311f, -3.29685f, 11.0867f},  // 61
      {0.0f, -3.32351f, 11.281f},  // 62
      {0.996311f, -3.29685f, 11.0867f},  // 63
      {2.20919f, -3.49007f, 10.1277f},  // 64
      {1.06922f, -3.37969f, 11.0401f},  // 65
      {0.0f, -3.3998f, 11.2526f},  // 66
      {-1.06922f, -3.37969f, 11.0401f},  // 67
  }};
  return kPoints;
}

double mean_face_outer_eye_distance() {
  const auto& p = mean_face_landmarks_3d();
  return (p[36] - p[45]).cast<double>().norm();
}

LandmarkFit fit_landmark_model(const Landmarks68& landmarks) {
  const auto& model = mean_face_landmarks_3d();
  const int n = kNumLandmarks - kFirstFitLandmark;
  // Model in image axes: x right, y down, z away from the camera (a rotation by pi about x).
  Eigen::MatrixXd X(n, 3), Y(n, 2);
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3f& m = model[kFirstFitLandmark + k];
    X.row(k) << m.x(), -m.y(), -m.z();
    Y.row(k) << landmarks[kFirstFitLandmark + k].x(), landmarks[kFirstFitLandmark + k].y();
  }
  Eigen::RowVector3d xm = X.colwise().mean();
  Eigen::RowVector2d ym = Y.colwise().mean();
  Eigen::MatrixXd Xc = X.rowwise() - xm, Yc = Y.rowwise() - ym;

  // Affine camera by least squares, then the nearest scaled orthographic one.
  Eigen::Matrix<double, 3, 2> Pt = (Xc.transpose() * Xc).ldlt().solve(Xc.transpose() * Yc);
  Eigen::Matrix<double, 2, 3> P = Pt.transpose();
  // Dynamic-size SVD: GCC 12 reports false "maybe uninitialized" inside the fixed-size one.
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Eigen::MatrixXd(P), Eigen::ComputeThinU | Eigen::ComputeThinV);
  Eigen::Matrix<double, 2, 3> R2 = svd.matrixU() * svd.matrixV().transpose();
  LandmarkFit fit;
  fit.rotation.row(0) = R2.row(0);
  fit.rotation.row(1) = R2.row(1);
  fit.rotation.row(2) = R2.row(0).cross(R2.row(1));

  // 2D Procrustes (similarity, no reflection) of the posed model onto the landmarks.
  Eigen::MatrixXd Mc = Xc * R2.transpose();  // n x 2, centred
  Eigen::Matrix2d C = Mc.transpose() * Yc;     // sum m y^T
  double a = C(0, 0) + C(1, 1), b = C(0, 1) - C(1, 0);
  double norm = std::hypot(a, b);
  double mm = Mc.squaredNorm();
  double s = norm / mm;
  Eigen::Matrix2d Rs;  // rotation taking m to y: maximises tr(Rs C), [c -s; s c] with (c, s) ~ (a, b)
  double c = a / norm, sn = b / norm;
  Rs << c, -sn, sn, c;
  Eigen::MatrixXd fitted = s * Mc * Rs.transpose();
  double rms = std::sqrt((fitted - Yc).rowwise().squaredNorm().mean());
  fit.scale = s;
  fit.translation = (ym - xm * (s * Rs * R2).transpose()).transpose();
  // The in-plane part of the Procrustes rotation belongs to the head pose too.
  Eigen::Matrix3d Rz = Eigen::Matrix3d::Identity();
  Rz.topLeftCorner<2, 2>() = Rs;
  fit.rotation = Rz * fit.rotation;
  fit.residual = rms / (s * mean_face_outer_eye_distance());
  return fit;
}

double rotation_angle_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  Eigen::Matrix3d r = a * b.transpose();
  double c = std::clamp(0.5 * (r.trace() - 1.0), -1.0, 1.0);
  return std::acos(c) * 180.0 / std::numbers::pi;
}

}  // namespace facexfer::sfm
