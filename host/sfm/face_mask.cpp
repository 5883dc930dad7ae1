#include "host/sfm/face_mask.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace facexfer::sfm {

namespace {
cv::Point2f cvp(const Eigen::Vector2f& p) { return {p.x(), p.y()}; }
}  // namespace

FaceRegion face_region(const Landmarks68& lm, cv::Size size, const FaceMaskOptions& options) {
  Eigen::Vector2f up = lm[27] - lm[8];
  const float height = up.norm();
  up /= std::max(height, 1e-6f);
  std::vector<cv::Point2f> pts;
  for (const auto& p : lm) pts.push_back(cvp(p));
  for (int k = 17; k <= 26; ++k) pts.push_back(cvp(lm[k] + up * static_cast<float>(options.forehead * height)));
  // The temples: the top of the jaw line raised half as much, so the outline is not cut at the brows' ends.
  for (int k : {0, 16}) pts.push_back(cvp(lm[k] + up * static_cast<float>(0.5 * options.forehead * height)));

  FaceRegion r;
  cv::convexHull(pts, r.outline);
  std::vector<cv::Point> poly;
  for (const auto& p : r.outline) poly.emplace_back(cvRound(p.x), cvRound(p.y));
  r.mask = cv::Mat::zeros(size, CV_8UC1);
  cv::fillConvexPoly(r.mask, poly, cv::Scalar(255), cv::LINE_8);
  if (options.margin_px > 0) {
    cv::Mat k = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * options.margin_px + 1, 2 * options.margin_px + 1));
    cv::erode(r.mask, r.inner, k, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  } else {
    r.inner = r.mask.clone();
  }
  for (int k = 60; k <= 67; ++k) r.mouth.push_back(cvp(lm[k]));
  return r;
}

std::vector<Eigen::Vector2f> face_grid_points(const FaceRegion& region, const Landmarks68& lm, double step) {
  std::vector<Eigen::Vector2f> out;
  const double min_d2 = 0.25 * step * step;
  for (double y = step; y < region.inner.rows; y += step) {
    for (double x = step; x < region.inner.cols; x += step) {
      int xi = static_cast<int>(std::lround(x)), yi = static_cast<int>(std::lround(y));
      if (xi >= region.inner.cols || yi >= region.inner.rows || !region.inner.at<uint8_t>(yi, xi)) continue;
      Eigen::Vector2f p(static_cast<float>(x), static_cast<float>(y));
      if (cv::pointPolygonTest(region.mouth, cv::Point2f(p.x(), p.y()), false) > 0) continue;
      bool near = false;
      for (const auto& l : lm)
        if ((l - p).squaredNorm() < min_d2) {
          near = true;
          break;
        }
      if (!near) out.push_back(p);
    }
  }
  return out;
}

Landmarks68 separate_landmark_vertices(const Landmarks68& in) {
  Landmarks68 lm = in;
  Eigen::Vector2f down = in[8] - in[27];
  down /= std::max(down.norm(), 1e-6f);
  // Inner lips: upper 61, 62, 63 face lower 67, 66, 65. Keep at least 0.5 px between them along
  // the face's vertical, moving each by half the shortfall.
  const int pairs[3][2] = {{61, 67}, {62, 66}, {63, 65}};
  for (const auto& pr : pairs) {
    float gap = (lm[pr[1]] - lm[pr[0]]).dot(down);
    if (gap < 0.5f) {
      float shift = 0.5f * (0.5f - gap);
      lm[pr[0]] -= down * shift;
      lm[pr[1]] += down * shift;
    }
  }
  Eigen::Vector2f centre = Eigen::Vector2f::Zero();
  for (const auto& p : in) centre += p;
  centre /= static_cast<float>(kNumLandmarks);
  for (int i = 1; i < kNumLandmarks; ++i) {
    for (int j = 0; j < i; ++j) {
      if ((lm[i] - lm[j]).squaredNorm() >= 0.09f) continue;
      Eigen::Vector2f d = centre - lm[i];
      float len = d.norm();
      lm[i] += len > 1e-6f ? d * (0.3f / len) : Eigen::Vector2f(0.3f, 0.0f);
    }
  }
  return lm;
}

}  // namespace facexfer::sfm
