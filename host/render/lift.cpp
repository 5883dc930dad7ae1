#include "host/render/lift.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace facexfer::render {

namespace {

// The front-surface snap of LiftOptions for the covered pixel (x, y); returns it unchanged when
// nothing nearby is clearly in front.
Eigen::Vector2i snap_to_front(const RenderImages& img, int x, int y, int radius, float tolerance, bool* snapped) {
  auto depth_at = [&](int px, int py) { return img.depth[static_cast<size_t>(py) * img.width + px]; };
  float front = depth_at(x, y);
  for (int py = std::max(0, y - radius); py <= std::min(img.height - 1, y + radius); ++py)
    for (int px = std::max(0, x - radius); px <= std::min(img.width - 1, x + radius); ++px)
      if ((px - x) * (px - x) + (py - y) * (py - y) <= radius * radius && img.triangle_at(px, py) >= 0)
        front = std::min(front, depth_at(px, py));
  *snapped = false;
  if (!(depth_at(x, y) > front + tolerance)) return {x, y};
  // Nearest pixel of the front surface; ties: smallest row, then column (scan order).
  Eigen::Vector2i best(x, y);
  int best_d2 = std::numeric_limits<int>::max();
  for (int py = std::max(0, y - radius); py <= std::min(img.height - 1, y + radius); ++py)
    for (int px = std::max(0, x - radius); px <= std::min(img.width - 1, x + radius); ++px) {
      const int d2 = (px - x) * (px - x) + (py - y) * (py - y);
      if (d2 > radius * radius || d2 >= best_d2 || img.triangle_at(px, py) < 0) continue;
      if (depth_at(px, py) <= front + tolerance) {
        best_d2 = d2;
        best = {px, py};
      }
    }
  *snapped = true;
  return best;
}

}  // namespace

Result<std::vector<LiftedPoint>> lift_points(const RenderImages& images, std::span<const Eigen::Vector2f> points,
                                             const LiftOptions& options) {
  const int max_radius = options.max_radius;
  std::vector<LiftedPoint> out;
  out.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2f& p = points[i];
    if (!std::isfinite(p.x()) || !std::isfinite(p.y())) return error("point " + std::to_string(i) + " is not finite");
    // Clamp into the image first so that a point just outside still finds the border pixels.
    const int x = std::clamp(static_cast<int>(std::lround(p.x())), 0, images.width - 1);
    const int y = std::clamp(static_cast<int>(std::lround(p.y())), 0, images.height - 1);
    const auto hit = images.nearest_covered(x, y, max_radius);
    if (!hit) {
      return error("point " + std::to_string(i) + " at pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                   ") has no mesh within " + std::to_string(max_radius) + " pixels");
    }
    LiftedPoint lp;
    lp.pixel = *hit;
    if (options.front_radius > 0) {
      lp.pixel = snap_to_front(images, hit->x(), hit->y(), options.front_radius, options.front_tolerance,
                               &lp.snapped_to_front);
    }
    lp.point = images.surface_point(lp.pixel.x(), lp.pixel.y());
    lp.moved_pixels = (lp.pixel.cast<float>() - p).norm();
    out.push_back(lp);
  }
  return out;
}

}  // namespace facexfer::render
