#include "host/sfm/face_mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <unordered_map>

namespace facexfer::sfm {

namespace {

uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<uint64_t>(static_cast<uint32_t>(a)) << 32) | static_cast<uint32_t>(b);
}

double min_angle_deg(const Eigen::Vector2f& a, const Eigen::Vector2f& b, const Eigen::Vector2f& c) {
  auto angle = [](const Eigen::Vector2f& p, const Eigen::Vector2f& q, const Eigen::Vector2f& r) {
    Eigen::Vector2d u = (q - p).cast<double>(), v = (r - p).cast<double>();
    double cross = u.x() * v.y() - u.y() * v.x();
    return std::atan2(std::abs(cross), u.dot(v)) * 180.0 / std::numbers::pi;
  };
  return std::min({angle(a, b, c), angle(b, c, a), angle(c, a, b)});
}

}  // namespace

Result<MatrixX3i> triangulate_face_points(const std::vector<Eigen::Vector2f>& points, const cv::Mat& region_mask,
                                          const std::vector<int>& mouth_vertices,
                                          const std::vector<int>& protected_vertices, double step,
                                          const FaceTriangulationOptions& options) {
  if (points.size() < 3) return error("triangulation needs at least 3 points");
  float x0 = points[0].x(), x1 = x0, y0 = points[0].y(), y1 = y0;
  for (const auto& p : points) {
    x0 = std::min(x0, p.x()), x1 = std::max(x1, p.x());
    y0 = std::min(y0, p.y()), y1 = std::max(y1, p.y());
  }
  // Subdiv2D wants every point strictly inside its rectangle.
  cv::Rect rect(static_cast<int>(std::floor(x0)) - 2, static_cast<int>(std::floor(y0)) - 2,
                static_cast<int>(std::ceil(x1 - x0)) + 5, static_cast<int>(std::ceil(y1 - y0)) + 5);
  cv::Subdiv2D subdiv(rect);
  // Subdiv2D numbers its vertices itself (the first ones are the virtual outer triangle), so keep
  // the map from its ids back to ours.
  std::unordered_map<int, int> from_subdiv;
  for (size_t i = 0; i < points.size(); ++i) {
    int id = subdiv.insert(cv::Point2f(points[i].x(), points[i].y()));
    if (from_subdiv.count(id)) return error("triangulation: points " + std::to_string(from_subdiv[id]) + " and " +
                                            std::to_string(i) + " coincide");
    from_subdiv[id] = static_cast<int>(i);
  }
  // Walk the triangles through the quad-edge structure to get vertex ids, not coordinates.
  std::vector<cv::Vec6f> unused;
  std::vector<int> leading;
  subdiv.getLeadingEdgeList(leading);
  std::vector<std::array<int, 3>> tris;
  {
    std::map<std::array<int, 3>, bool> seen;
    for (int e0 : leading) {
      for (int e : {e0, subdiv.symEdge(e0)}) {
        std::array<int, 3> v{};
        int edge = e;
        bool ok = true;
        for (int k = 0; k < 3; ++k) {
          int org = subdiv.edgeOrg(edge);
          auto it = from_subdiv.find(org);
          if (it == from_subdiv.end()) {
            ok = false;
            break;
          }
          v[k] = it->second;
          edge = subdiv.getEdge(edge, cv::Subdiv2D::NEXT_AROUND_LEFT);
        }
        if (!ok || edge != e) continue;  // touches the virtual outer vertices, or not a triangle
        std::array<int, 3> key = v;
        std::rotate(key.begin(), std::min_element(key.begin(), key.end()), key.end());
        if (seen.emplace(key, true).second) tris.push_back(key);
      }
    }
  }
  std::sort(tris.begin(), tris.end());  // deterministic order

  auto P = [&](int i) -> const Eigen::Vector2f& { return points[static_cast<size_t>(i)]; };
  std::vector<cv::Point2f> mouth_poly;
  for (int i : mouth_vertices) mouth_poly.emplace_back(P(i).x(), P(i).y());
  std::vector<char> is_mouth(points.size(), 0);
  for (int i : mouth_vertices) is_mouth[static_cast<size_t>(i)] = 1;

  std::vector<std::array<int, 3>> kept;
  for (const auto& t : tris) {
    Eigen::Vector2f a = P(t[0]), b = P(t[1]), c = P(t[2]);
    float area2 = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (std::abs(area2) < 1e-6f) continue;  // collinear
    Eigen::Vector2f g = (a + b + c) / 3.0f;
    int gx = std::clamp(static_cast<int>(std::lround(g.x())), 0, region_mask.cols - 1);
    int gy = std::clamp(static_cast<int>(std::lround(g.y())), 0, region_mask.rows - 1);
    if (!region_mask.at<uint8_t>(gy, gx)) continue;
    if (is_mouth[static_cast<size_t>(t[0])] && is_mouth[static_cast<size_t>(t[1])] && is_mouth[static_cast<size_t>(t[2])] &&
        mouth_poly.size() >= 3 && cv::pointPolygonTest(mouth_poly, cv::Point2f(g.x(), g.y()), false) >= 0)
      continue;
    // Counter-clockwise with y up == clockwise in image coordinates (negative area there).
    std::array<int, 3> o = t;
    if (area2 > 0) std::swap(o[1], o[2]);
    kept.push_back(o);
  }

  std::vector<char> is_protected(points.size(), 0);
  for (int i : protected_vertices) is_protected[static_cast<size_t>(i)] = 1;
  const double max_edge = options.max_border_edge_steps * step;
  for (int pass = 0; pass < options.border_passes; ++pass) {
    std::unordered_map<uint64_t, int> edge_count;
    std::vector<int> vertex_count(points.size(), 0);
    for (const auto& t : kept)
      for (int k = 0; k < 3; ++k) {
        ++edge_count[edge_key(t[k], t[(k + 1) % 3])];
        ++vertex_count[static_cast<size_t>(t[k])];
      }
    std::vector<std::array<int, 3>> next;
    bool removed = false;
    for (const auto& t : kept) {
      bool border = false;
      double longest = 0;
      for (int k = 0; k < 3; ++k) {
        // The mouth's rim (an edge of mouth vertices) is a border by design, not a sliver to trim.
        if (edge_count[edge_key(t[k], t[(k + 1) % 3])] == 1 &&
            !(is_mouth[static_cast<size_t>(t[k])] && is_mouth[static_cast<size_t>(t[(k + 1) % 3])]))
          border = true;
        longest = std::max(longest, static_cast<double>((P(t[k]) - P(t[(k + 1) % 3])).norm()));
      }
      bool bad = border && (longest > max_edge || min_angle_deg(P(t[0]), P(t[1]), P(t[2])) < options.min_border_angle_deg);
      if (bad) {
        bool orphans = false;
        for (int k = 0; k < 3; ++k)
          if (is_protected[static_cast<size_t>(t[k])] && vertex_count[static_cast<size_t>(t[k])] <= 1) orphans = true;
        if (!orphans) {
          for (int k = 0; k < 3; ++k) --vertex_count[static_cast<size_t>(t[k])];
          removed = true;
          continue;
        }
      }
      next.push_back(t);
    }
    kept.swap(next);
    if (!removed) break;
  }
  if (kept.empty()) return error("triangulation: no triangle is left inside the face region");
  MatrixX3i F(static_cast<Eigen::Index>(kept.size()), 3);
  for (size_t i = 0; i < kept.size(); ++i) F.row(static_cast<Eigen::Index>(i)) << kept[i][0], kept[i][1], kept[i][2];
  return F;
}

}  // namespace facexfer::sfm
