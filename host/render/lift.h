// Lifting 2D image points onto the rendered surface through the triangle-id / barycentric
// targets of a render: the way `facexfer landmarks` turns dlib's 68 pixels into surface points.
#pragma once

#include <Eigen/Core>

#include <span>
#include <vector>

#include "host/core/status.h"
#include "host/mesh/mesh.h"
#include "host/render/renderer.h"

namespace facexfer::render {

struct LiftedPoint {
  SurfacePoint point;       // triangle + barycentrics on the rendered mesh (never a bare vertex)
  Eigen::Vector2i pixel;    // the pixel it was read from
  float moved_pixels = 0;   // distance from the requested point to that pixel's centre
  bool snapped_to_front = false;  // moved by the front-surface snap (LiftOptions)
};

struct LiftOptions {
  // A point on background (or outside the image) moves to the nearest covered pixel within
  // this many pixels (RenderImages::nearest_covered); none that close is an error.
  int max_radius = 50;
  // Front-surface snap: a 2D landmark on the edge of an opening (eyelid margin, the line between
  // the lips, the jaw outline) often hits the surface behind it (eyeball, mouth socket, neck)
  // through the gap. When the pixel's depth is more than `front_tolerance` (depth units) behind
  // the nearest depth within `front_radius` pixels, the point moves to the nearest pixel of that
  // front surface (depth within front_tolerance of the minimum). 0 disables the snap.
  int front_radius = 0;
  float front_tolerance = 0.f;
};

// Each point (pixel-index coordinates, camera.h) is rounded to its pixel, then moved as the
// options say. Error naming the point when no covered pixel is close enough.
Result<std::vector<LiftedPoint>> lift_points(const RenderImages& images, std::span<const Eigen::Vector2f> points,
                                             const LiftOptions& options);

}  // namespace facexfer::render
