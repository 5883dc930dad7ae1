// Dense tracks from the reference frame (DESIGN §2.4): OpenCV's DIS optical flow from the
// reference to each frame and back, a forward-backward consistency check, and the measurement
// matrix W of the tracked points.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "host/core/status.h"
#include "host/sfm/face_detector.h"
#include "host/mesh/mesh.h"
#include "host/sfm/factorization.h"

namespace facexfer::sfm {

struct DenseTrackOptions {
  // Forward-backward check (Sundaram et al. 2010): a track is kept where
  // |F(p) + B(p + F(p))|^2 <= fb_relative * (|F|^2 + |B|^2) + fb_threshold^2.
  double fb_threshold = 0.75;  // px
  double fb_relative = 0.01;
  // cv::DISOpticalFlow preset: 0 ultrafast, 1 fast, 2 medium.
  int preset = 2;
  // The finest pyramid level the flow is computed on (0 = full resolution); -1 keeps the
  // preset's (medium: 1, half resolution, then upscaled). Full resolution: on the synthetic Lee
  // Perry-Smith clip (tests/sfm/synthetic_video_test.cpp) e3D 5.2 -> 3.7 %, flow time about x2.
  int finest_scale = 0;
  // The flow runs on high-passed images, I - Gaussian(I, sigma), with sigma this fraction of the
  // reference frame's outer-eye-corner distance (landmarks 36-45); 0 runs it on the frames as they
  // are. Why: a head turning under a fixed light changes its shading, and DIS (brightness
  // constancy, per-patch mean normalisation) follows the shading as if it were motion; the shading
  // is smooth, the skin's texture is not. On the synthetic Lee Perry-Smith clip (a light fixed to
  // the camera) the tracks' error against the truth falls from 1.31 to 0.73 px and e3D from 3.7 to
  // 1.7 %; sigma 2-5 px (at 80 px between the eye corners) all score 1.7-1.9 %.
  double highpass_sigma = 0.035;
};

struct DenseTrackFrame {
  const cv::Mat* gray = nullptr;  // CV_8UC1, same size as the reference
  Landmarks68 landmarks;          // detected in this frame: they seed the flow (a landmark affine
                                  // map) and are the landmark tracks
};

struct DenseTracks {
  Eigen::MatrixXd W;  // 2f x n; frame 0 = the reference (exactly the points)
  MatrixXb visible;   // f x n
  std::vector<double> visible_fraction;  // per frame (frame 0: 1)
};

// Tracks `points` (n, reference image pixels) into every frame. The first `num_landmarks` points
// are the landmarks (in order 0..67): their tracks are each frame's detected landmarks, not the
// flow (dlib measures the same facial point in every view, so the factorization averages its
// noise over the views instead of carrying the reference frame's whole-pixel rounding along), and
// they are always visible. visible_fraction counts the other points. `flow_out` (optional) receives, per frame,
// the forward flow (CV_32FC2) with failed pixels set to NaN, for the debug pictures.
Result<DenseTracks> track_points_dense(const cv::Mat& reference_gray, const Landmarks68& reference_landmarks,
                                       const std::vector<DenseTrackFrame>& frames,
                                       const std::vector<Eigen::Vector2f>& points, int num_landmarks,
                                       const DenseTrackOptions& options = {}, std::vector<cv::Mat>* flow_out = nullptr);

// The image the flow runs on (see DenseTrackOptions::highpass_sigma): I - Gaussian(I, sigma_px),
// doubled, around grey 128, 8-bit; `gray` itself when sigma_px <= 0.
cv::Mat flow_image(const cv::Mat& gray, double sigma_px);

// A colour picture of a flow field (hue = direction, brightness = length, black = failed check).
cv::Mat flow_to_color(const cv::Mat& flow);

}  // namespace facexfer::sfm
