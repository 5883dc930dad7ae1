#include "host/sfm/dense_tracks.h"

#include <cmath>
#include <limits>
#include <Eigen/Cholesky>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

namespace facexfer::sfm {

namespace {

// Least-squares affine map (2x3) taking the points a to b.
cv::Matx23d landmark_affine(const Landmarks68& a, const Landmarks68& b) {
  Eigen::MatrixXd A(kNumLandmarks, 3), B(kNumLandmarks, 2);
  for (int k = 0; k < kNumLandmarks; ++k) {
    A.row(k) << a[k].x(), a[k].y(), 1.0;
    B.row(k) << b[k].x(), b[k].y();
  }
  Eigen::Matrix<double, 3, 2> X = (A.transpose() * A).ldlt().solve(A.transpose() * B);
  return cv::Matx23d(X(0, 0), X(1, 0), X(2, 0), X(0, 1), X(1, 1), X(2, 1));
}

// The displacement field p -> T(p) - p on an image of `size`.
cv::Mat affine_flow(const cv::Matx23d& T, cv::Size size) {
  cv::Mat flow(size, CV_32FC2);
  for (int y = 0; y < size.height; ++y) {
    auto* row = flow.ptr<cv::Vec2f>(y);
    for (int x = 0; x < size.width; ++x) {
      row[x][0] = static_cast<float>(T(0, 0) * x + T(0, 1) * y + T(0, 2) - x);
      row[x][1] = static_cast<float>(T(1, 0) * x + T(1, 1) * y + T(1, 2) - y);
    }
  }
  return flow;
}

cv::Vec2f sample_bilinear(const cv::Mat& flow, float x, float y) {
  int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  float fx = x - static_cast<float>(x0), fy = y - static_cast<float>(y0);
  x0 = std::clamp(x0, 0, flow.cols - 1);
  y0 = std::clamp(y0, 0, flow.rows - 1);
  int x1 = std::min(x0 + 1, flow.cols - 1), y1 = std::min(y0 + 1, flow.rows - 1);
  const cv::Vec2f& a = flow.at<cv::Vec2f>(y0, x0);
  const cv::Vec2f& b = flow.at<cv::Vec2f>(y0, x1);
  const cv::Vec2f& c = flow.at<cv::Vec2f>(y1, x0);
  const cv::Vec2f& d = flow.at<cv::Vec2f>(y1, x1);
  return (a * (1 - fx) + b * fx) * (1 - fy) + (c * (1 - fx) + d * fx) * fy;
}

}  // namespace

cv::Mat flow_image(const cv::Mat& gray, double sigma_px) {
  if (!(sigma_px > 0)) return gray;
  cv::Mat f, blur, out;
  gray.convertTo(f, CV_32F);
  cv::GaussianBlur(f, blur, cv::Size(0, 0), sigma_px);
  // x2 keeps the texture's contrast in 8 bits (the high-passed skin spans about +-30 grey levels).
  cv::Mat hp = (f - blur) * 2.0 + 128.0;
  hp.convertTo(out, CV_8U);  // saturating
  return out;
}

Result<DenseTracks> track_points_dense(const cv::Mat& ref, const Landmarks68& ref_lm,
                                       const std::vector<DenseTrackFrame>& frames,
                                       const std::vector<Eigen::Vector2f>& points, int num_landmarks,
                                       const DenseTrackOptions& options, std::vector<cv::Mat>* flow_out) {
  if (ref.empty() || ref.type() != CV_8UC1) return error("dense tracks: the reference frame must be 8-bit grey");
  if (num_landmarks != 0 && num_landmarks != kNumLandmarks) return error("dense tracks: num_landmarks must be 0 or 68");
  const int f = static_cast<int>(frames.size()) + 1;
  const int n = static_cast<int>(points.size());
  DenseTracks out;
  out.W.resize(2 * f, n);
  out.visible = MatrixXb::Constant(f, n, true);
  out.visible_fraction.assign(static_cast<size_t>(f), 1.0);
  for (int j = 0; j < n; ++j) {
    out.W(0, j) = points[static_cast<size_t>(j)].x();
    out.W(1, j) = points[static_cast<size_t>(j)].y();
  }
  if (flow_out) flow_out->assign(frames.size(), cv::Mat());

  // One DIS instance per frame: the frames are independent, and OpenCV parallelises inside.
  cv::Ptr<cv::DISOpticalFlow> dis = cv::DISOpticalFlow::create(options.preset);
  if (options.finest_scale >= 0) dis->setFinestScale(options.finest_scale);
  const double a2 = options.fb_threshold * options.fb_threshold;
  if (!(options.highpass_sigma >= 0)) return error("dense tracks: highpass_sigma must be >= 0");
  const double sigma_px = options.highpass_sigma * (ref_lm[36] - ref_lm[45]).norm();
  const cv::Mat ref_flow = flow_image(ref, sigma_px);
  for (int i = 1; i < f; ++i) {
    const DenseTrackFrame& fr = frames[static_cast<size_t>(i - 1)];
    if (!fr.gray || fr.gray->size() != ref.size() || fr.gray->type() != CV_8UC1)
      return error("dense tracks: frame " + std::to_string(i) + " is not an 8-bit grey image of the reference's size");
    // Seed both directions with the landmarks' affine map: DIS refines from there, so large head
    // motion (and scale change) away from the reference frame still converges.
    cv::Matx23d T = landmark_affine(ref_lm, fr.landmarks);
    cv::Matx23d Ti;
    cv::invertAffineTransform(T, Ti);
    cv::Mat fwd = affine_flow(T, ref.size());
    cv::Mat bwd = affine_flow(Ti, ref.size());
    const cv::Mat frame_flow = flow_image(*fr.gray, sigma_px);
    dis->calc(ref_flow, frame_flow, fwd);  // uses fwd as the initial flow (same size, CV_32FC2)
    dis->calc(frame_flow, ref_flow, bwd);

    int seen = 0;
    for (int j = 0; j < num_landmarks; ++j) {
      out.W(2 * i, j) = fr.landmarks[static_cast<size_t>(j)].x();
      out.W(2 * i + 1, j) = fr.landmarks[static_cast<size_t>(j)].y();
    }
    for (int j = num_landmarks; j < n; ++j) {
      const Eigen::Vector2f& p = points[static_cast<size_t>(j)];
      cv::Vec2f F = sample_bilinear(fwd, p.x(), p.y());
      float qx = p.x() + F[0], qy = p.y() + F[1];
      bool inside = qx >= 0 && qy >= 0 && qx <= static_cast<float>(ref.cols - 1) && qy <= static_cast<float>(ref.rows - 1);
      bool ok = inside;
      if (inside) {
        cv::Vec2f B = sample_bilinear(bwd, qx, qy);
        double ex = F[0] + B[0], ey = F[1] + B[1];
        double lim = options.fb_relative * (F.dot(F) + B.dot(B)) + a2;
        ok = ex * ex + ey * ey <= lim;
      }
      if (ok) {
        out.W(2 * i, j) = qx;
        out.W(2 * i + 1, j) = qy;
        ++seen;
      } else {
        out.visible(i, j) = false;
        out.W(2 * i, j) = out.W(2 * i + 1, j) = std::numeric_limits<double>::quiet_NaN();
      }
    }
    out.visible_fraction[static_cast<size_t>(i)] =
        n > num_landmarks ? static_cast<double>(seen) / (n - num_landmarks) : 1.0;
    if (flow_out) {
      // Mark the pixels that fail the check, for the picture.
      for (int y = 0; y < fwd.rows; ++y)
        for (int x = 0; x < fwd.cols; ++x) {
          cv::Vec2f& F = fwd.at<cv::Vec2f>(y, x);
          float qx = static_cast<float>(x) + F[0], qy = static_cast<float>(y) + F[1];
          bool ok = qx >= 0 && qy >= 0 && qx <= static_cast<float>(ref.cols - 1) && qy <= static_cast<float>(ref.rows - 1);
          if (ok) {
            cv::Vec2f B = sample_bilinear(bwd, qx, qy);
            double ex = F[0] + B[0], ey = F[1] + B[1];
            ok = ex * ex + ey * ey <= options.fb_relative * (F.dot(F) + B.dot(B)) + a2;
          }
          if (!ok) F = cv::Vec2f(std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::quiet_NaN());
        }
      (*flow_out)[static_cast<size_t>(i - 1)] = fwd;
    }
  }
  return out;
}

cv::Mat flow_to_color(const cv::Mat& flow) {
  cv::Mat hsv(flow.size(), CV_8UC3, cv::Scalar(0, 0, 0));
  float max_len = 1e-3f;
  for (int y = 0; y < flow.rows; ++y)
    for (int x = 0; x < flow.cols; ++x) {
      cv::Vec2f v = flow.at<cv::Vec2f>(y, x);
      if (std::isfinite(v[0])) max_len = std::max(max_len, std::hypot(v[0], v[1]));
    }
  for (int y = 0; y < flow.rows; ++y)
    for (int x = 0; x < flow.cols; ++x) {
      cv::Vec2f v = flow.at<cv::Vec2f>(y, x);
      if (!std::isfinite(v[0])) continue;
      double ang = std::atan2(v[1], v[0]);  // -pi..pi
      auto h = static_cast<uint8_t>((ang + CV_PI) / (2 * CV_PI) * 179.0);
      auto val = static_cast<uint8_t>(std::min(255.0, 255.0 * std::hypot(v[0], v[1]) / max_len));
      hsv.at<cv::Vec3b>(y, x) = cv::Vec3b(h, 255, std::max<uint8_t>(val, 40));
    }
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  return bgr;
}

}  // namespace facexfer::sfm
