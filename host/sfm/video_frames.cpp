#include "host/sfm/video_frames.h"

#include <algorithm>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

namespace facexfer::sfm {

Status for_each_video_frame(const std::filesystem::path& path, const VideoReadOptions& options,
                            const std::function<Status(VideoFrame&&)>& on_frame, VideoInfo* info) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return error("cannot read video " + path.string() + ": no such file");
  if (std::filesystem::is_directory(path, ec)) return error("cannot read video " + path.string() + ": it is a folder");
  if (!std::ifstream(path, std::ios::binary)) return error("cannot read video " + path.string() + ": permission denied");
  if (options.stride < 1 || options.start < 0 || options.max_frames < 0 || options.max_side < 0)
    return error("video frame selection: stride must be >= 1; start, max frames and max side >= 0");

  // Only the FFmpeg back-end: OpenCV's image-sequence and MJPEG fallbacks would accept odd files.
  cv::VideoCapture cap(path.string(), cv::CAP_FFMPEG);
  if (!cap.isOpened())
    return error("cannot read video " + path.string() + ": not a video file OpenCV (FFmpeg) can decode");

  VideoInfo local;
  VideoInfo& vi = info ? *info : local;
  vi = VideoInfo{};
  vi.fps = cap.get(cv::CAP_PROP_FPS);
  cv::Mat decoded;
  int index = 0;
  for (;; ++index) {
    if (options.max_frames > 0 && vi.frames_used >= options.max_frames) break;
    bool wanted = index >= options.start && (index - options.start) % options.stride == 0;
    if (!wanted) {
      if (!cap.grab()) break;  // decodes but skips the colour conversion
      continue;
    }
    if (!cap.read(decoded) || decoded.empty()) break;
    VideoFrame f;
    f.index = index;
    if (decoded.channels() == 1) {
      cv::cvtColor(decoded, f.bgr, cv::COLOR_GRAY2BGR);
    } else if (decoded.channels() == 3) {
      f.bgr = decoded;
    } else {
      return error("cannot read video " + path.string() + ": frames with " + std::to_string(decoded.channels()) +
                   " channels are not supported");
    }
    vi.source_width = f.bgr.cols;
    vi.source_height = f.bgr.rows;
    int side = std::max(f.bgr.cols, f.bgr.rows);
    if (options.max_side > 0 && side > options.max_side) {
      double s = static_cast<double>(options.max_side) / side;
      cv::Mat small;
      cv::resize(f.bgr, small, cv::Size(), s, s, cv::INTER_AREA);
      f.bgr = small;
    } else {
      f.bgr = f.bgr.clone();  // VideoCapture reuses its buffer
    }
    cv::cvtColor(f.bgr, f.gray, cv::COLOR_BGR2GRAY);
    vi.width = f.gray.cols;
    vi.height = f.gray.rows;
    ++vi.frames_used;
    FX_RETURN_IF_ERROR(on_frame(std::move(f)));
  }
  vi.frames_read = index;
  if (index == 0) return error("cannot read video " + path.string() + ": it holds no decodable frame");
  if (vi.frames_used == 0)
    return error("video " + path.string() + " has " + std::to_string(index) + " frames, none selected from frame " +
                 std::to_string(options.start));
  return ok_status();
}

}  // namespace facexfer::sfm
