// Connectivity of the reconstructed face (DESIGN §2.6): Delaunay triangulation of the tracked
// points in the reference frame, with the border slivers and the mouth opening removed.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "host/core/status.h"
#include "host/mesh/mesh.h"

namespace facexfer::sfm {

struct FaceTriangulationOptions {
  // A border triangle goes when its longest edge exceeds this many grid steps (the Delaunay
  // triangulation covers the convex hull, so concave parts of the border grow long triangles)...
  double max_border_edge_steps = 2.5;
  // ...or when its smallest angle is below this (a sliver).
  double min_border_angle_deg = 12.0;
  int border_passes = 8;
};

// Triangulates `points` (#P, image pixels of the reference frame, pairwise distinct).
//   region_mask: CV_8UC1, triangles whose centroid falls outside (mask == 0) are dropped.
//   mouth_vertices: indices in `points` of the mouth opening's outline, in order round it (the
//     inner-lip landmarks 60-67 and any points along the lines between them); a triangle made
//     only of them whose centroid lies inside their polygon is the mouth opening, dropped, and
//     the border pass leaves the opening's rim alone.
//   protected_vertices: points that must stay referenced (the landmarks): a border triangle is
//     kept when removing it would leave one of them without any triangle.
//   step: the grid step in pixels.
// Returns #F x 3 triangles, counter-clockwise when seen with +y up (image y flipped), i.e. from
// the camera in the output frame. Error when nothing is left.
Result<MatrixX3i> triangulate_face_points(const std::vector<Eigen::Vector2f>& points, const cv::Mat& region_mask,
                                          const std::vector<int>& mouth_vertices,
                                          const std::vector<int>& protected_vertices, double step,
                                          const FaceTriangulationOptions& options = {});

}  // namespace facexfer::sfm
