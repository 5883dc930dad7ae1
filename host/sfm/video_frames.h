// Decoding a video into the frames the video stage works on (DESIGN §2.1). OpenCV inside.
#pragma once

#include <filesystem>
#include <functional>
#include <opencv2/core.hpp>

#include "host/core/status.h"

namespace facexfer::sfm {

struct VideoFrame {
  int index = 0;  // frame number in the video, 0-based
  cv::Mat gray;   // CV_8UC1, at the working size
  cv::Mat bgr;    // CV_8UC3, at the working size
};

struct VideoReadOptions {
  int start = 0;       // first frame number to use
  int stride = 1;      // use every stride-th frame from start (skipped frames are grabbed, not converted)
  int max_frames = 0;  // at most this many frames (0 = to the end)
  int max_side = 0;    // frames whose longer side exceeds this are downscaled to it (0 = never)
};

struct VideoInfo {
  int width = 0, height = 0;  // working size (after max_side)
  int source_width = 0, source_height = 0;
  double fps = 0;
  int frames_read = 0;  // frames decoded or grabbed (the whole file unless max_frames stopped early)
  int frames_used = 0;  // frames handed to the callback
};

// Decodes the selected frames one by one and hands each to `on_frame` (which keeps what it needs;
// a non-ok Status from it stops the decoding and is returned). Errors: the file is missing or
// unreadable, OpenCV cannot decode it ("not a video"), it holds no frame, or the selection holds
// none.
Status for_each_video_frame(const std::filesystem::path& path, const VideoReadOptions& options,
                            const std::function<Status(VideoFrame&&)>& on_frame, VideoInfo* info = nullptr);

}  // namespace facexfer::sfm
