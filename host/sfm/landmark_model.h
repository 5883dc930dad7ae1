// The built-in landmark model of the neutral-frame selection (DESIGN §2.2): the 68 rest
// landmarks of ICT FaceKit's generic neutral face, and its Procrustes fit to one frame's
// detected landmarks.
#pragma once

#include <Eigen/Core>
#include <array>

#include "host/mesh/mesh.h"
#include "host/sfm/face_detector.h"

namespace facexfer::sfm {

// ICT FaceKit's 68 rest landmarks (cm, +Y up, the face looks along +Z), iBUG order.
const std::array<Eigen::Vector3f, kNumLandmarks>& mean_face_landmarks_3d();

// Distance between the outer eye corners (landmarks 36 and 45) of the model: 8.918 cm.
double mean_face_outer_eye_distance();

// Landmarks used to judge expression and pose: brows, nose, eyes and lips (17-67). The jaw line
// (0-16) is left out because it is a silhouette: under yaw its points slide along the face, and
// that would read as "overreacted".
constexpr int kFirstFitLandmark = 17;

struct LandmarkFit {
  // RMS distance over landmarks 17-67 between the detected points and the model after the fit,
  // divided by the fitted outer-eye-corner distance: 0 for a perfect match, about 0.03-0.05 for
  // a neutral real face (identity differs from the mean face), more with an open mouth or raised
  // brows.
  double residual = 0;
  // Head pose: image = scale * rotation.topRows(2) * model + translation, with image axes (x right,
  // y down) and the model in the image-axis frame (x, -y, -z). rotation is a proper rotation.
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  double scale = 0;  // pixels per cm
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();
};

// Procrustes of one frame's landmarks against the 2D landmark model posed like the face: an
// affine camera is fitted to the 3D model, projected to the nearest scaled orthographic camera
// (so head rotation is not counted as expression), and the posed 2D model is aligned to the
// detected landmarks by a similarity (2D Procrustes); the residual is what remains.
LandmarkFit fit_landmark_model(const Landmarks68& landmarks);

// Angle in degrees between two head rotations.
double rotation_angle_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

}  // namespace facexfer::sfm
