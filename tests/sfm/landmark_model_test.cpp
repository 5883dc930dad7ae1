// The built-in landmark model is ICT FaceKit's rest landmarks, and its fit behaves: a projection
// of the model itself fits perfectly at any pose, an open mouth does not.
#include "host/sfm/landmark_model.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>

#include "host/io/landmarks_json.h"
#include "host/io/obj.h"
#include "tests/common/test_data.h"

namespace facexfer::sfm {
namespace {

TEST(SfmLandmarkModel, ConstantsAreIctFaceKitsLandmarks) {
  auto mesh = io::read_obj(testing::data_path("ict-facekit/generic_neutral_mesh.obj"));
  ASSERT_TRUE(mesh.ok()) << mesh.status().message();
  auto lm = io::read_landmarks_json(testing::data_path("ict-facekit/vertex_indices.json"), *mesh);
  ASSERT_TRUE(lm.ok()) << lm.status().message();
  MatrixX3f P = landmark_positions(*mesh, *lm);
  double max_err = 0;
  for (int k = 0; k < kNumLandmarks; ++k)
    max_err = std::max(max_err, static_cast<double>((P.row(k).transpose() - mean_face_landmarks_3d()[k]).norm()));
  std::printf("max difference to the ICT files: %.2g cm\n", max_err);
  EXPECT_LT(max_err, 1e-4);
  EXPECT_NEAR(mean_face_outer_eye_distance(), 8.918, 0.01);
}

// The model seen by a scaled orthographic camera, in image axes.
Landmarks68 project_model(const Eigen::Matrix3d& R, double scale, Eigen::Vector2d t) {
  Landmarks68 out;
  for (int k = 0; k < kNumLandmarks; ++k) {
    const Eigen::Vector3f& m = mean_face_landmarks_3d()[k];
    Eigen::Vector3d x(m.x(), -m.y(), -m.z());
    Eigen::Vector3d p = R * x;
    out[k] = (scale * p.head<2>() + t).cast<float>();
  }
  return out;
}

TEST(SfmLandmarkModel, PoseIsNotExpression) {
  for (double yaw : {0.0, 15.0, -25.0}) {
    Eigen::Matrix3d R = (Eigen::AngleAxisd(yaw * M_PI / 180, Eigen::Vector3d::UnitY()) *
                         Eigen::AngleAxisd(10 * M_PI / 180, Eigen::Vector3d::UnitX()) *
                         Eigen::AngleAxisd(5 * M_PI / 180, Eigen::Vector3d::UnitZ()))
                            .toRotationMatrix();
    LandmarkFit fit = fit_landmark_model(project_model(R, 7.0, {200, 150}));
    std::printf("yaw %.0f: residual %.2g, rotation error %.2g deg, scale %.4f\n", yaw, fit.residual,
                rotation_angle_deg(fit.rotation, R), fit.scale);
    EXPECT_LT(fit.residual, 1e-4);
    EXPECT_LT(rotation_angle_deg(fit.rotation, R), 0.1);
    EXPECT_NEAR(fit.scale, 7.0, 1e-3);
  }
}

TEST(SfmLandmarkModel, OpenMouthIsOverreacted) {
  Landmarks68 lm = project_model(Eigen::Matrix3d::Identity(), 7.0, {200, 150});
  const double neutral = fit_landmark_model(lm).residual;
  // Drop the jaw, lower lip and chin by 40% of the eye-corner distance.
  for (int k : {5, 6, 7, 8, 9, 10, 11, 55, 56, 57, 58, 59, 65, 66, 67}) lm[k].y() += 0.4f * 7.0f * 8.918f;
  const double open = fit_landmark_model(lm).residual;
  std::printf("residual neutral %.3g, open mouth %.3f\n", neutral, open);
  EXPECT_GT(open, 0.06);  // the default threshold
}

}  // namespace
}  // namespace facexfer::sfm
