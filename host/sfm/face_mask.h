// The face region on the reference frame (DESIGN §2.3): the hull of the 68 landmarks extended
// upward over the forehead, and the sample points of the dense tracks inside it.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "host/mesh/mesh.h"
#include "host/sfm/face_detector.h"

namespace facexfer::sfm {

struct FaceMaskOptions {
  // The brow points are moved up by this fraction of the face height (nose bridge 27 to chin 8)
  // to cover the forehead; 0.5 reaches about the hair line on a typical face.
  double forehead = 0.5;
  // Sample points keep this many pixels inside the mask outline, off the background and hair
  // edge where the flow mixes the face with what is behind it.
  int margin_px = 2;
};

struct FaceRegion {
  cv::Mat mask;                   // CV_8UC1, 255 inside the outline (the full region)
  cv::Mat inner;                  // CV_8UC1, the mask eroded by margin_px: where grid points go
  std::vector<cv::Point2f> outline;  // the convex outline polygon, image pixels
  std::vector<cv::Point2f> mouth;    // the inner-lip polygon 60-67 (the mouth opening)
};

// The region for one frame's landmarks on an image of `size`.
FaceRegion face_region(const Landmarks68& landmarks, cv::Size size, const FaceMaskOptions& options = {});

// Grid points (step `step` px, on whole multiples of it) inside region.inner and outside the mouth
// opening, leaving out those closer than step/2 to a landmark (the landmarks are vertices of their
// own; a grid point on top of one would make a sliver). Row-major order, so the result is
// deterministic.
std::vector<Eigen::Vector2f> face_grid_points(const FaceRegion& region, const Landmarks68& landmarks, double step);

// The landmarks as mesh vertices: dlib's points are whole pixels, so on a closed mouth the upper
// and lower inner lip (61-63 and 67-65) can coincide, and other pairs too. Coincident points are
// moved apart (inner lips by up to 0.5 px along the face's vertical, others by 0.3 px towards the
// face centre) so that every landmark is its own vertex and the mouth stays an opening.
Landmarks68 separate_landmark_vertices(const Landmarks68& landmarks);

}  // namespace facexfer::sfm
