#include "host/sfm/reconstruct.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <future>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numbers>
#include <numeric>
#include <optional>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <sys/resource.h>

#include "host/sfm/dense_tracks.h"
#include "host/sfm/face_detector.h"
#include "host/sfm/face_mask.h"
#include "host/sfm/face_mesh.h"
#include "host/sfm/factorization.h"
#include "host/sfm/landmark_model.h"
#include "host/sfm/neutral_frames.h"
#include "host/sfm/video_frames.h"

namespace facexfer::sfm {

namespace {

using Clock = std::chrono::steady_clock;

// CPU time of the whole process (every thread), seconds. On a shared machine wall-clock time
// measures the neighbours too; CPU time measures us.
double process_cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

class StepTimer {
 public:
  explicit StepTimer(ReconstructReport& r)
      : report_(r), start_(Clock::now()), last_(start_), cpu_start_(process_cpu_seconds()), cpu_last_(cpu_start_) {}
  void lap(const std::string& name) {
    auto now = Clock::now();
    double cpu = process_cpu_seconds();
    report_.seconds.emplace_back(name, std::chrono::duration<double>(now - last_).count());
    report_.cpu_seconds.emplace_back(name, cpu - cpu_last_);
    last_ = now;
    cpu_last_ = cpu;
    report_.total_seconds = std::chrono::duration<double>(now - start_).count();
    report_.total_cpu_seconds = cpu - cpu_start_;
  }

 private:
  ReconstructReport& report_;
  Clock::time_point start_, last_;
  double cpu_start_, cpu_last_;
};

// A bounded hand-over between the decoding thread and the landmark loop, so that decoding (one
// core) overlaps the model load and dlib (the other) while at most `capacity` frames wait.
class FrameQueue {
 public:
  explicit FrameQueue(size_t capacity) : capacity_(capacity) {}
  // Blocks while full; false when the consumer has cancelled.
  bool push(VideoFrame&& f) {
    std::unique_lock lock(m_);
    not_full_.wait(lock, [&] { return q_.size() < capacity_ || cancelled_; });
    if (cancelled_) return false;
    q_.push_back(std::move(f));
    not_empty_.notify_one();
    return true;
  }
  // Blocks while empty; false at the end of the stream.
  bool pop(VideoFrame& f) {
    std::unique_lock lock(m_);
    not_empty_.wait(lock, [&] { return !q_.empty() || closed_; });
    if (q_.empty()) return false;
    f = std::move(q_.front());
    q_.pop_front();
    not_full_.notify_one();
    return true;
  }
  void close() {
    std::lock_guard lock(m_);
    closed_ = true;
    not_empty_.notify_all();
  }
  void cancel() {
    std::lock_guard lock(m_);
    cancelled_ = true;
    q_.clear();
    not_full_.notify_all();
  }

 private:
  size_t capacity_;
  std::mutex m_;
  std::condition_variable not_full_, not_empty_;
  std::deque<VideoFrame> q_;
  bool closed_ = false, cancelled_ = false;
};

ImageRGB8 to_rgb8(const cv::Mat& bgr) {
  ImageRGB8 img;
  img.width = bgr.cols;
  img.height = bgr.rows;
  img.pixels.resize(static_cast<size_t>(3) * img.width * img.height);
  cv::Mat wrap(bgr.rows, bgr.cols, CV_8UC3, img.pixels.data());
  cv::cvtColor(bgr, wrap, cv::COLOR_BGR2RGB);
  return img;
}

// Bounding box of the landmarks.
FaceBox landmark_box(const Landmarks68& lm) {
  FaceBox b{lm[0].x(), lm[0].y(), lm[0].x(), lm[0].y()};
  for (const auto& p : lm) {
    b.x0 = std::min(b.x0, p.x()), b.x1 = std::max(b.x1, p.x());
    b.y0 = std::min(b.y0, p.y()), b.y1 = std::max(b.y1, p.y());
  }
  return b;
}

// The detector box expressed relative to the landmarks' box, so it can follow the landmarks.
struct BoxRelation {
  float l = 0, t = 0, r = 0, b = 0;  // offsets in units of the landmark box's width / height
};
BoxRelation relate(const FaceBox& det, const FaceBox& lmb) {
  float w = std::max(lmb.x1 - lmb.x0, 1.0f), h = std::max(lmb.y1 - lmb.y0, 1.0f);
  return {(det.x0 - lmb.x0) / w, (det.y0 - lmb.y0) / h, (det.x1 - lmb.x1) / w, (det.y1 - lmb.y1) / h};
}
FaceBox apply(const BoxRelation& rel, const FaceBox& lmb) {
  float w = std::max(lmb.x1 - lmb.x0, 1.0f), h = std::max(lmb.y1 - lmb.y0, 1.0f);
  return {lmb.x0 + rel.l * w, lmb.y0 + rel.t * h, lmb.x1 + rel.r * w, lmb.y1 + rel.b * h};
}

void pose_angles(const Eigen::Matrix3d& R, FrameReport& fr) {
  // The model looks along -z in image axes (towards the camera); where does that end up?
  Eigen::Vector3d d = R * Eigen::Vector3d(0, 0, -1);
  const double k = 180.0 / std::numbers::pi;
  fr.yaw_deg = std::atan2(d.x(), -d.z()) * k;
  fr.pitch_deg = std::atan2(-d.y(), -d.z()) * k;
  fr.roll_deg = std::atan2(R(1, 0), R(0, 0)) * k;
}

cv::Vec3f sample_color(const cv::Mat& bgr, float x, float y) {
  cv::Mat patch;
  cv::getRectSubPix(bgr, cv::Size(1, 1), cv::Point2f(x, y), patch, CV_32F);
  return patch.at<cv::Vec3f>(0, 0);
}

std::string fmt(double v, int digits = 2) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

}  // namespace

Result<Reconstruction> reconstruct(const std::filesystem::path& video, const ReconstructOptions& opt) {
  auto say = [&](const std::string& s) {
    if (opt.progress) opt.progress(s);
  };
  FX_RETURN_IF_ERROR(validate_reconstruct_options(opt));

  Reconstruction out;
  ReconstructReport& rep = out.report;
  rep.video = video.string();
  rep.stride = opt.stride;
  rep.neutral_threshold = opt.neutral_threshold;
  StepTimer timer(rep);

  // --- 1. Decode (one thread) while the model loads and the landmarks run (this thread). -------
  say("reading " + video.string() + " and loading the landmark model");
  VideoReadOptions vro;
  vro.start = opt.start;
  vro.stride = opt.stride;
  vro.max_frames = opt.max_frames;
  vro.max_side = opt.max_side;
  VideoInfo info;
  FrameQueue queue(48);
  std::future<Status> decoder = std::async(std::launch::async, [&] {
    Status s = for_each_video_frame(
        video, vro,
        [&](VideoFrame&& f) { return queue.push(std::move(f)) ? ok_status() : error("cancelled"); }, &info);
    queue.close();
    return s;
  });
  auto finish_decoder = [&](const Status& why) {
    queue.cancel();
    Status s = decoder.get();
    return s.ok() || s.message() == "cancelled" ? why : s;
  };

  FaceDetectorOptions fdo;
  fdo.max_detection_side = 0;  // frames are at most max_side already
  auto detector_or = FaceDetector::create(opt.shape_predictor, fdo);
  if (!detector_or.ok()) return finish_decoder(detector_or.status().with_context("loading the landmark model"));
  FaceDetector detector = std::move(*detector_or);
  timer.lap("load landmark model");

  struct Observed {
    int frame;
    cv::Mat gray;
    Landmarks68 lm;
    LandmarkFit fit;
  };
  std::vector<Observed> obs;
  cv::Mat best_bgr;
  double best_residual = std::numeric_limits<double>::infinity();
  int used = 0, since_detection = opt.detect_every;
  bool tracking = false;
  BoxRelation rel;
  Landmarks68 last_lm;
  VideoFrame vf;
  while (queue.pop(vf)) {
    ++used;
    ImageRGB8 rgb = to_rgb8(vf.bgr);
    std::optional<Landmarks68> lm;
    LandmarkFit fit;
    if (tracking && since_detection < opt.detect_every) {
      auto fitted = detector.fit_landmarks(rgb, apply(rel, landmark_box(last_lm)));
      if (fitted.ok()) {
        fit = fit_landmark_model(*fitted);
        // A refit that drifted off the face reads as a wild residual: detect again instead.
        if (fit.residual <= 3.0 * opt.neutral_threshold) lm = *fitted;
      }
      ++since_detection;
    }
    if (!lm) {
      auto det = detector.detect_largest(rgb);
      ++rep.detections;
      since_detection = 1;
      if (det.ok()) {
        lm = det->landmarks;
        fit = fit_landmark_model(*lm);
        rel = relate(det->box, landmark_box(*lm));
      } else if (det.status().message().rfind("no face", 0) != 0) {
        return finish_decoder(det.status());
      }
    }
    FrameReport fr;
    fr.frame = vf.index;
    if (!lm) {
      fr.status = "no face";
      tracking = false;
      ++rep.frames_no_face;
    } else {
      tracking = true;
      last_lm = *lm;
      fr.status = "kept";
      fr.residual = fit.residual;
      pose_angles(fit.rotation, fr);
      if (fit.residual < best_residual) best_residual = fit.residual, best_bgr = vf.bgr;
      obs.push_back({vf.index, vf.gray, *lm, fit});
    }
    rep.frames.push_back(fr);
    if (used % 50 == 0) say("landmarks: " + std::to_string(used) + " frames (" + std::to_string(rep.detections) + " detections)");
  }
  Status decoded = decoder.get();
  if (!decoded.ok()) return decoded;
  rep.frames_in_video = info.frames_read;
  rep.frames_decoded = used;
  rep.video_width = info.width;
  rep.video_height = info.height;
  rep.fps = info.fps;
  timer.lap("decode + landmarks");
  say("landmarks: " + std::to_string(used) + " frames, " + std::to_string(obs.size()) + " with a face, " +
      std::to_string(rep.detections) + " detector runs");

  if (obs.empty())
    return error("no face found in any of the " + std::to_string(used) + " frames of " + video.string() +
                 " (dlib's frontal face detector needs a face of at least ~80 px, seen from the front)");

  // --- 2. Neutral frames and the reference. ----------------------------------------------------
  std::vector<LandmarkFit> fits;
  for (const auto& o : obs) fits.push_back(o.fit);
  double lowest = std::numeric_limits<double>::infinity();
  for (const auto& fi : fits) lowest = std::min(lowest, fi.residual);
  const double threshold = std::max(opt.neutral_threshold, opt.neutral_relative * lowest);
  rep.neutral_threshold = threshold;
  NeutralSelection sel = select_neutral_frames(fits, threshold);
  auto frame_report = [&](int obs_index) -> FrameReport& {
    int frame = obs[static_cast<size_t>(obs_index)].frame;
    for (auto& fr : rep.frames)
      if (fr.frame == frame) return fr;
    return rep.frames.front();  // unreachable: every observation has its report
  };
  for (int i : sel.overreacted) frame_report(i).status = "overreacted";
  rep.frames_overreacted = static_cast<int>(sel.overreacted.size());
  rep.frames_kept = static_cast<int>(sel.kept.size());
  if (static_cast<int>(sel.kept.size()) < opt.min_frames)
    return error("too few usable frames in " + video.string() + ": " + std::to_string(sel.kept.size()) +
                 " neutral of " + std::to_string(used) + " read (" + std::to_string(rep.frames_no_face) +
                 " without a face, " + std::to_string(rep.frames_overreacted) + " overreacted above residual " +
                 fmt(threshold, 3) + "); need at least " + std::to_string(opt.min_frames) +
                 " (use a longer video, a smaller --stride, or a larger --threshold)");
  const Observed& ref = obs[static_cast<size_t>(sel.reference)];
  rep.reference_frame = ref.frame;
  rep.reference_residual = ref.fit.residual;
  std::vector<int> candidates;
  for (int i : sel.kept) {
    const LandmarkFit& fi = fits[static_cast<size_t>(i)];
    double ratio = fi.scale / ref.fit.scale;
    if (rotation_angle_deg(fi.rotation, ref.fit.rotation) <= opt.max_flow_rotation_deg &&
        ratio <= opt.max_flow_scale && ratio >= 1.0 / opt.max_flow_scale)
      candidates.push_back(i);
  }
  std::vector<int> chosen = select_pose_diverse_frames(fits, candidates, sel.reference, opt.flow_frames);
  double max_pose_rotation = 0;
  for (int i : chosen)
    max_pose_rotation = std::max(max_pose_rotation, rotation_angle_deg(fits[static_cast<size_t>(i)].rotation, ref.fit.rotation));
  auto too_little_motion = [&](double deg) {
    return error("too little head motion for depth in " + video.string() + ": the head turns at most " + fmt(deg, 1) +
                 " degrees from the reference frame among the neutral frames (need " + fmt(opt.min_rotation_deg, 1) +
                 "); film the face while turning the head left, right, up and down");
  };
  if (max_pose_rotation < opt.min_rotation_deg) return too_little_motion(max_pose_rotation);
  timer.lap("neutral frames");
  say("reference frame " + std::to_string(ref.frame) + " (residual " + fmt(ref.fit.residual, 3) + "), " +
      std::to_string(sel.kept.size()) + " neutral frames, " + std::to_string(sel.overreacted.size()) +
      " overreacted; tracking " + std::to_string(chosen.size()) + " (head rotation up to " + fmt(max_pose_rotation, 1) + " deg)");

  // --- 3. Mask and the points to track: the 68 landmarks first, then the grid. -----------------
  FaceMaskOptions fmo;
  fmo.forehead = opt.forehead;
  FaceRegion region = face_region(ref.lm, ref.gray.size(), fmo);
  Landmarks68 ref_vertices = separate_landmark_vertices(ref.lm);
  std::vector<Eigen::Vector2f> points(ref_vertices.begin(), ref_vertices.end());
  std::vector<Eigen::Vector2f> grid = face_grid_points(region, ref_vertices, opt.grid_step);
  points.insert(points.end(), grid.begin(), grid.end());
  rep.grid_points = static_cast<int>(grid.size());
  timer.lap("mask");

  // --- 4. Dense tracks. ------------------------------------------------------------------------
  say("optical flow to " + std::to_string(chosen.size() - 1) + " frames, " + std::to_string(points.size()) + " tracks");
  std::vector<DenseTrackFrame> track_frames;
  for (size_t k = 1; k < chosen.size(); ++k) {
    const Observed& o = obs[static_cast<size_t>(chosen[k])];
    track_frames.push_back({&o.gray, o.lm});
  }
  DenseTrackOptions dto;
  dto.fb_threshold = opt.fb_threshold;
  dto.highpass_sigma = opt.flow_highpass;
  std::vector<cv::Mat> flows;
  FX_ASSIGN_OR_RETURN(DenseTracks tracks, track_points_dense(ref.gray, ref_vertices, track_frames, points, kNumLandmarks,
                                                             dto, opt.debug_dir.empty() ? nullptr : &flows));
  timer.lap("optical flow");

  // Keep the landmarks and the grid tracks seen in enough frames.
  // Those seen in fewer, but in at least opt.min_late_fraction, are placed afterwards under the
  // cameras of the others (step 5b).
  std::vector<int> keep, late;
  for (int j = 0; j < static_cast<int>(points.size()); ++j) {
    double frac = static_cast<double>(tracks.visible.col(j).count()) / static_cast<double>(chosen.size());
    if (j < kNumLandmarks || frac >= opt.min_track_fraction)
      keep.push_back(j);
    else if (frac >= opt.min_late_fraction)
      late.push_back(j);
  }
  rep.tracks_dropped_visibility = static_cast<int>(points.size() - keep.size() - late.size());

  // --- 5. Factorization, repeated without the outliers: tracks that slid onto the background or
  //        the hair, and frames whose landmarks are off (motion blur, a lost fit). -----------------
  std::vector<int> rows(chosen.size());  // tracked frames in use, as indices into `chosen`
  std::iota(rows.begin(), rows.end(), 0);
  Factorization fac;
  Eigen::MatrixXd W;
  MatrixXb vis;
  std::vector<double> frame_lm_rms;
  double track_limit = std::numeric_limits<double>::infinity();
  for (int round = 0;; ++round) {
    const int n = static_cast<int>(keep.size()), f = static_cast<int>(rows.size());
    W.resize(2 * f, n);
    vis.resize(f, n);
    for (int r = 0; r < f; ++r)
      for (int c = 0; c < n; ++c) {
        const int i = rows[static_cast<size_t>(r)], j = keep[static_cast<size_t>(c)];
        W(2 * r, c) = tracks.W(2 * i, j);
        W(2 * r + 1, c) = tracks.W(2 * i + 1, j);
        vis(r, c) = tracks.visible(i, j);
      }
    // A grid track may have lost its frames to the frame outliers: it needs two views.
    std::vector<int> cols;
    for (int c = 0; c < n; ++c)
      if (c < kNumLandmarks || vis.col(c).count() >= 2) cols.push_back(c);
    if (static_cast<int>(cols.size()) < n) {
      std::vector<int> k2;
      for (int c : cols) k2.push_back(keep[static_cast<size_t>(c)]);
      keep.swap(k2);
      continue;
    }
    rep.missing_fraction = 1.0 - static_cast<double>(vis.count()) / static_cast<double>(vis.size());
    auto fr = factorize_rigid(W, vis);
    if (!fr.ok()) {
      if (fr.status().message().find("degenerate") != std::string::npos) return too_little_motion(max_pose_rotation);
      return fr.status().with_context("reconstructing " + video.string());
    }
    fac = std::move(*fr);
    frame_lm_rms.assign(static_cast<size_t>(f), 0.0);
    for (int r = 0; r < f; ++r) {
      double s2 = 0;
      for (int c = 0; c < kNumLandmarks; ++c) s2 += reprojection_residual(fac, W, r, c).squaredNorm();
      frame_lm_rms[static_cast<size_t>(r)] = std::sqrt(s2 / kNumLandmarks);
    }
    if (round == 3) break;
    // Per-track RMS residual; drop grid tracks far above the typical one.
    std::vector<double> track_rms(static_cast<size_t>(n));
    for (int c = 0; c < n; ++c) {
      double s2 = 0;
      int cnt = 0;
      for (int r = 0; r < f; ++r)
        if (vis(r, c)) s2 += reprojection_residual(fac, W, r, c).squaredNorm(), ++cnt;
      track_rms[static_cast<size_t>(c)] = std::sqrt(s2 / std::max(cnt, 1));
    }
    auto median = [](std::vector<double> v) {
      std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
      return v[v.size() / 2];
    };
    track_limit = std::max(opt.outlier_factor * median(track_rms), 1.0);
    // Frames are judged more strictly than tracks: a frame whose landmarks sit 2x further from the
    // rigid fit than the typical frame is a lost fit or motion blur, and it bends every track.
    const double frame_limit = std::max(2.0 * median(frame_lm_rms), 1.5);
    std::vector<int> next_keep, next_rows;
    for (int c = 0; c < n; ++c)
      if (c < kNumLandmarks || track_rms[static_cast<size_t>(c)] <= track_limit)
        next_keep.push_back(keep[static_cast<size_t>(c)]);
    for (int r = 0; r < f; ++r)
      if (r == 0 || frame_lm_rms[static_cast<size_t>(r)] <= frame_limit) next_rows.push_back(rows[static_cast<size_t>(r)]);
    if (next_rows.size() < 3) next_rows = rows;  // keep enough views rather than fail
    const int dropped_tracks = n - static_cast<int>(next_keep.size());
    const int dropped_frames = f - static_cast<int>(next_rows.size());
    rep.tracks_dropped_outlier += dropped_tracks;
    rep.frames_dropped_outlier += dropped_frames;
    if (dropped_tracks == 0 && dropped_frames == 0) break;
    for (size_t r = 0; r < rows.size(); ++r)
      if (std::find(next_rows.begin(), next_rows.end(), rows[r]) == next_rows.end())
        frame_report(chosen[static_cast<size_t>(rows[r])]).status = "outlier";
    keep.swap(next_keep);
    rows.swap(next_rows);
  }
  const int f = static_cast<int>(rows.size());

  // --- 5b. The tracks seen in too few frames for the factorization (near the silhouette, where a
  //         turning head hides them), each placed under the cameras now fixed, so that the face
  //         has no hole there and they cannot bend the cameras. Kept when the frames that see
  //         them fix the depth and they fit within half the outlier limit. ----------------------
  {
    Eigen::VectorXd w(2 * f);
    std::vector<bool> seen(static_cast<size_t>(f));
    std::vector<Eigen::Vector3d> placed;
    for (int j : late) {
      for (int r = 0; r < f; ++r) {
        const int i = rows[static_cast<size_t>(r)];
        seen[static_cast<size_t>(r)] = tracks.visible(i, j);
        w(2 * r) = seen[static_cast<size_t>(r)] ? tracks.W(2 * i, j) : 0.0;
        w(2 * r + 1) = seen[static_cast<size_t>(r)] ? tracks.W(2 * i + 1, j) : 0.0;
      }
      Eigen::Vector3d p;
      double rms = 0;
      if (triangulate_track(fac, w, seen, opt.late_depth_ratio, p, &rms) && rms <= 0.5 * track_limit) {
        keep.push_back(j);
        placed.push_back(p);
      }
    }
    rep.tracks_placed_late = static_cast<int>(placed.size());
    rep.tracks_dropped_visibility += static_cast<int>(late.size() - placed.size());
    const auto n0 = fac.points.rows();
    fac.points.conservativeResize(n0 + static_cast<Eigen::Index>(placed.size()), 3);
    for (size_t k = 0; k < placed.size(); ++k)
      fac.points.row(n0 + static_cast<Eigen::Index>(k)) = placed[k].transpose();
  }
  rep.reprojection_rms_px = fac.rms;
  rep.singular_ratio = fac.singular_ratio;
  rep.max_rotation_deg = fac.max_rotation_deg;
  if (fac.max_rotation_deg < opt.min_rotation_deg) return too_little_motion(fac.max_rotation_deg);

  // Depth reflection: camera z points away from the camera, so the nose tip (30) must have a
  // smaller z than the eyes (36-47).
  auto nose_depth = [&]() {
    double eyes = 0;
    for (int k = 36; k <= 47; ++k) eyes += fac.points(k, 2);
    return eyes / 12.0 - fac.points(30, 2);  // > 0: nose nearer the camera
  };
  if (nose_depth() < 0) {
    reflect_depth(fac);
    rep.depth_reflected = true;
  }
  timer.lap("factorization");

  // Landmark reprojection against dlib's landmarks in each tracked frame.
  {
    double all = 0, inner = 0;
    int n_all = 0, n_inner = 0;
    for (int r = 0; r < f; ++r) {
      const int i = rows[static_cast<size_t>(r)];
      const Observed& o = obs[static_cast<size_t>(chosen[static_cast<size_t>(i)])];
      double s2 = 0;
      for (int k = 0; k < kNumLandmarks; ++k) {
        Eigen::Vector2d p = fac.cameras.middleRows<2>(2 * r) * fac.points.row(k).transpose() + fac.translation.segment<2>(2 * r);
        double e2 = (p - o.lm[static_cast<size_t>(k)].cast<double>()).squaredNorm();
        all += e2, ++n_all, s2 += e2;
        if (k >= kFirstFitLandmark) inner += e2, ++n_inner;
      }
      FrameReport& frr = frame_report(chosen[static_cast<size_t>(i)]);
      frr.status = "tracked";
      frr.landmark_rms_px = std::sqrt(s2 / kNumLandmarks);
      frr.track_fraction = tracks.visible_fraction[static_cast<size_t>(i)];
    }
    rep.landmark_rms_px = std::sqrt(all / n_all);
    rep.landmark_rms_inner_px = std::sqrt(inner / n_inner);
    rep.frames_tracked = f;
  }

  // --- 6. Mesh. --------------------------------------------------------------------------------
  int n = static_cast<int>(keep.size());
  std::vector<Eigen::Vector2f> ref_pts(static_cast<size_t>(n));
  for (int c = 0; c < n; ++c) ref_pts[static_cast<size_t>(c)] = points[static_cast<size_t>(keep[static_cast<size_t>(c)])];
  std::vector<int> mouth, landmark_ids(kNumLandmarks);
  std::iota(landmark_ids.begin(), landmark_ids.end(), 0);  // landmarks are the first 68 kept points
  // The points the triangulation takes (columns of fac.points); all but the grid points beside
  // the mouth line (below).
  std::vector<int> cols;
  if (opt.mouth_opening) {
    // The mouth as a cut along both inner lips, not only between the inner-lip landmarks: on a
    // closed mouth the lips are about a pixel apart, and grid points beside the slit joined the
    // lips across it between the landmarks, so that an opening jaw stretched the triangles there
    // (streaks on the demo's open mouths). Points every half grid step along the inner-lip lines
    // 60-61-...-64 (upper) and 64-65-...-60 (lower), placed in 3D on the line between their two
    // landmarks (an affine camera keeps the ratio, so they are what tracking them would give,
    // without the flow's noise across the slit), make the lines edges of the triangulation; the
    // grid points nearer than 0.75 steps to a line give way to them.
    const Eigen::MatrixXd lm3 = fac.points.topRows(kNumLandmarks);
    const double spacing = 0.5 * opt.grid_step;
    const int ring[8] = {60, 61, 62, 63, 64, 65, 66, 67};
    std::vector<std::pair<Eigen::Vector2f, Eigen::Vector2f>> lines;
    std::vector<Eigen::Vector3d> extra3;
    for (int k = 0; k < 8; ++k) {
      const int a = ring[k], b = ring[(k + 1) % 8];
      mouth.push_back(a);
      const Eigen::Vector2f pa = ref_pts[size_t(a)], pb = ref_pts[size_t(b)];
      lines.emplace_back(pa, pb);
      const int m = static_cast<int>(std::floor(double((pb - pa).norm()) / spacing));
      for (int i = 1; i < m; ++i) {
        const double t = double(i) / double(m);
        mouth.push_back(n + static_cast<int>(extra3.size()));
        ref_pts.push_back(pa + float(t) * (pb - pa));
        extra3.push_back((1 - t) * lm3.row(a).transpose() + t * lm3.row(b).transpose());
      }
    }
    fac.points.conservativeResize(n + static_cast<Eigen::Index>(extra3.size()), 3);
    for (size_t k = 0; k < extra3.size(); ++k) fac.points.row(n + static_cast<Eigen::Index>(k)) = extra3[k].transpose();
    n += static_cast<int>(extra3.size());
    const double clear = 0.75 * opt.grid_step;
    auto near_line = [&](const Eigen::Vector2f& p) {
      for (const auto& [a, b] : lines) {
        const Eigen::Vector2f e = b - a;
        const float t = std::clamp(e.squaredNorm() > 0 ? (p - a).dot(e) / e.squaredNorm() : 0.0f, 0.0f, 1.0f);
        if ((a + t * e - p).norm() < clear) return true;
      }
      return false;
    };
    const int first_extra = n - static_cast<int>(extra3.size());
    for (int c = 0; c < n; ++c)
      if (c < kNumLandmarks || c >= first_extra || !near_line(ref_pts[size_t(c)])) cols.push_back(c);
    rep.mouth_line_points = static_cast<int>(extra3.size());
  } else {
    cols.resize(static_cast<size_t>(n));
    std::iota(cols.begin(), cols.end(), 0);
  }
  // Triangulation indices are positions in `cols`; mouth ids too.
  std::vector<int> pos_of(static_cast<size_t>(n), -1);
  for (size_t i = 0; i < cols.size(); ++i) pos_of[size_t(cols[i])] = static_cast<int>(i);
  std::vector<Eigen::Vector2f> tri_pts;
  for (int c : cols) tri_pts.push_back(ref_pts[size_t(c)]);
  for (int& m : mouth) m = pos_of[size_t(m)];
  cv::Mat tri_mask;
  cv::dilate(region.mask, tri_mask, cv::Mat(), cv::Point(-1, -1), 1);
  FX_ASSIGN_OR_RETURN(MatrixX3i F, triangulate_face_points(tri_pts, tri_mask, mouth, landmark_ids, opt.grid_step));
  for (Eigen::Index t = 0; t < F.rows(); ++t)
    for (int c = 0; c < 3; ++c) F(t, c) = cols[size_t(F(t, c))];
  // Drop grid vertices that no triangle uses; landmarks stay (vertex k = landmark k).
  std::vector<int> remap(static_cast<size_t>(n), -1);
  std::vector<char> used_v(static_cast<size_t>(n), 0);
  for (int t = 0; t < F.rows(); ++t)
    for (int c = 0; c < 3; ++c) used_v[static_cast<size_t>(F(t, c))] = 1;
  int nv = 0;
  for (int c = 0; c < n; ++c)
    if (c < kNumLandmarks || used_v[static_cast<size_t>(c)]) remap[static_cast<size_t>(c)] = nv++;
  for (int t = 0; t < F.rows(); ++t)
    for (int c = 0; c < 3; ++c) F(t, c) = remap[static_cast<size_t>(F(t, c))];

  // Output frame: x right, y up, z towards the viewer (a rotation of the camera frame by pi about
  // x), centred on the landmarks, in cm by the model's eye-corner distance.
  Eigen::Vector3d centre = fac.points.topRows(kNumLandmarks).colwise().mean().transpose();
  double eye_px = (fac.points.row(36) - fac.points.row(45)).norm();
  double scale = opt.scale_to_cm ? mean_face_outer_eye_distance() / eye_px : 1.0;
  rep.px_to_output = scale;
  rep.units = opt.scale_to_cm ? "cm" : "px";
  Mesh& mesh = out.rig.neutral;
  mesh.V.resize(nv, 3);
  mesh.C.resize(nv, 3);
  out.reference_pixels.resize(nv, 2);
  const cv::Mat& ref_bgr = best_bgr;
  for (int c = 0; c < n; ++c) {
    int v = remap[static_cast<size_t>(c)];
    if (v < 0) continue;
    Eigen::Vector3d p = (fac.points.row(c).transpose() - centre) * scale;
    mesh.V.row(v) << static_cast<float>(p.x()), static_cast<float>(-p.y()), static_cast<float>(-p.z());
    const Eigen::Vector2f& q = ref_pts[static_cast<size_t>(c)];
    out.reference_pixels.row(v) = q.transpose();
    cv::Vec3f bgr = sample_color(ref_bgr, q.x(), q.y());
    mesh.C.row(v) << bgr[2] / 255.0f, bgr[1] / 255.0f, bgr[0] / 255.0f;
  }
  mesh.F = F;
  mesh.face_polygon.resize(static_cast<size_t>(F.rows()));
  std::iota(mesh.face_polygon.begin(), mesh.face_polygon.end(), 0);
  mesh.polygon_sizes.assign(static_cast<size_t>(F.rows()), 3);
  out.rig.landmarks.points.resize(kNumLandmarks);
  for (int k = 0; k < kNumLandmarks; ++k) out.rig.landmarks.points[static_cast<size_t>(k)].vertex = k;
  FX_RETURN_IF_ERROR(validate_rig(out.rig, "reconstructed face"));
  rep.vertices = nv;
  rep.triangles = static_cast<int>(F.rows());
  {
    double eyes = 0;
    for (int k = 36; k <= 47; ++k) eyes += mesh.V(k, 2);
    rep.nose_depth_cm = mesh.V(30, 2) - eyes / 12.0;
    Eigen::MatrixXd a(kNumLandmarks, 3), b(kNumLandmarks, 3);
    for (int k = 0; k < kNumLandmarks; ++k) {
      a.row(k) = mesh.V.row(k).cast<double>();
      b.row(k) = mean_face_landmarks_3d()[static_cast<size_t>(k)].cast<double>().transpose();
    }
    rep.landmarks_vs_mean_face = similarity_aligned_error(a, b);
  }
  timer.lap("mesh");

  // --- Debug pictures. -------------------------------------------------------------------------
  if (!opt.debug_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(opt.debug_dir, ec);
    if (ec) return error("cannot create the debug folder " + opt.debug_dir.string() + ": " + ec.message());
    cv::Mat pic = ref_bgr.clone();
    std::vector<cv::Point> outline;
    for (const auto& p : region.outline) outline.emplace_back(cvRound(p.x), cvRound(p.y));
    cv::Mat tint = pic.clone();
    tint.setTo(cv::Scalar(0, 160, 0), region.mask);
    cv::addWeighted(pic, 0.75, tint, 0.25, 0, pic);
    cv::polylines(pic, outline, true, cv::Scalar(0, 255, 0), 1, cv::LINE_AA);
    for (const auto& p : ref.lm) cv::circle(pic, cv::Point(cvRound(p.x()), cvRound(p.y())), 2, cv::Scalar(0, 0, 255), -1, cv::LINE_AA);
    // The frame of widest head rotation shows the flow best.
    int widest = f > 1 ? rows[1] : 1;
    double widest_deg = -1;
    for (int r = 1; r < f; ++r) {
      Eigen::Vector3d r1 = fac.cameras.row(2 * r).transpose(), r2 = fac.cameras.row(2 * r + 1).transpose();
      double deg = std::acos(std::clamp(std::abs(r1.cross(r2).normalized().z()), 0.0, 1.0));
      if (deg > widest_deg) widest_deg = deg, widest = rows[static_cast<size_t>(r)];
    }
    bool ok = cv::imwrite((opt.debug_dir / "reference.png").string(), pic) &&
              cv::imwrite((opt.debug_dir / "mask.png").string(), region.mask) &&
              cv::imwrite((opt.debug_dir / "flow.png").string(), flow_to_color(flows[static_cast<size_t>(widest - 1)]));
    if (!ok) return error("cannot write the debug pictures into " + opt.debug_dir.string());
    timer.lap("debug pictures");
  }
  say("face: " + std::to_string(nv) + " vertices, " + std::to_string(F.rows()) + " triangles; reprojection RMS " +
      fmt(rep.reprojection_rms_px) + " px (landmarks " + fmt(rep.landmark_rms_px) + " px); " + fmt(rep.total_seconds, 1) + " s");
  return out;
}

std::string report_to_json(const ReconstructReport& r) {
  nlohmann::ordered_json j;
  j["video"] = r.video;
  j["working_size"] = {r.video_width, r.video_height};
  j["fps"] = r.fps;
  j["frames_in_video"] = r.frames_in_video;
  j["stride"] = r.stride;
  j["frames"] = {{"decoded", r.frames_decoded}, {"no_face", r.frames_no_face}, {"overreacted", r.frames_overreacted},
                 {"neutral", r.frames_kept}, {"tracked", r.frames_tracked}, {"detector_runs", r.detections}};
  j["reference_frame"] = r.reference_frame;
  j["reference_residual"] = r.reference_residual;
  j["neutral_threshold"] = r.neutral_threshold;
  j["tracks"] = {{"grid_points", r.grid_points}, {"dropped_low_visibility", r.tracks_dropped_visibility},
                 {"dropped_outliers", r.tracks_dropped_outlier}, {"placed_after_factorization", r.tracks_placed_late},
                 {"missing_fraction", r.missing_fraction}};
  j["frames"]["tracked_then_dropped_as_outliers"] = r.frames_dropped_outlier;
  j["mesh"] = {{"vertices", r.vertices}, {"triangles", r.triangles}, {"mouth_line_points", r.mouth_line_points},
               {"units", r.units}, {"units_per_px", r.px_to_output}};
  j["reprojection_rms_px"] = r.reprojection_rms_px;
  j["landmark_reprojection_rms_px"] = r.landmark_rms_px;
  j["landmark_reprojection_rms_px_without_jaw"] = r.landmark_rms_inner_px;
  j["max_head_rotation_deg"] = r.max_rotation_deg;
  j["singular_ratio"] = r.singular_ratio;
  j["depth_reflected"] = r.depth_reflected;
  j["nose_in_front_of_eyes"] = r.nose_depth_cm;
  j["landmarks_vs_mean_face"] = r.landmarks_vs_mean_face;
  nlohmann::ordered_json t = nlohmann::ordered_json::object();
  for (const auto& [name, s] : r.seconds) t[name] = s;
  t["total"] = r.total_seconds;
  j["seconds"] = t;
  nlohmann::ordered_json c = nlohmann::ordered_json::object();
  for (const auto& [name, sec] : r.cpu_seconds) c[name] = sec;
  c["total"] = r.total_cpu_seconds;
  j["cpu_seconds"] = c;
  nlohmann::ordered_json frames = nlohmann::ordered_json::array();
  for (const auto& fr : r.frames) {
    nlohmann::ordered_json e;
    e["frame"] = fr.frame;
    e["status"] = fr.status;
    if (fr.residual >= 0) {
      e["residual"] = fr.residual;
      e["yaw_deg"] = fr.yaw_deg;
      e["pitch_deg"] = fr.pitch_deg;
      e["roll_deg"] = fr.roll_deg;
    }
    if (fr.track_fraction >= 0) e["track_fraction"] = fr.track_fraction;
    if (fr.landmark_rms_px >= 0) e["landmark_rms_px"] = fr.landmark_rms_px;
    frames.push_back(e);
  }
  j["per_frame"] = frames;
  return j.dump(2) + "\n";
}

}  // namespace facexfer::sfm
