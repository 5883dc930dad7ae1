// Face and 68-landmark detection on RGB images: dlib's HOG frontal face detector plus its
// 68-point shape predictor (Debian's libdlib-data model). Used by `facexfer landmarks` (on
// renders of a mesh) and by the video stage (on decoded frames). The interface is dlib- and
// OpenCV-free: images are plain RGB8 byte arrays, points are Eigen vectors.
//
// Landmark order: the iBUG / Multi-PIE 68-point convention (jaw 0-16, brows 17-26, nose 27-35,
// eyes 36-47, outer lips 48-59, inner lips 60-67), as in DESIGN.md §1. Coordinates are pixel
// indices of the image given: x = column, y = row, so (c, r) is the centre of pixel (c, r).
// dlib's shape predictor rounds its output to whole pixels (its parts are integer points).
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "host/core/status.h"
#include "host/mesh/mesh.h"  // kNumLandmarks

namespace facexfer::sfm {

// An 8-bit RGB image, rows top to bottom, pixels left to right, 3 bytes per pixel, no padding:
// pixels.size() == 3 * width * height.
struct ImageRGB8 {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;
};

using Landmarks68 = std::array<Eigen::Vector2f, kNumLandmarks>;

// An axis-aligned box in pixels of the image given to the detector (full resolution, even when
// detection ran on a downscaled copy). [x0, x1) x [y0, y1).
struct FaceBox {
  float x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  float area() const { return (x1 - x0) * (y1 - y0); }
};

struct DetectedFace {
  FaceBox box;
  Landmarks68 landmarks;
  double score = 0;  // dlib's detection confidence (larger is surer); 0 for fit_landmarks
};

struct FaceDetectorOptions {
  // dlib's HOG detector costs about O(pixels) and finds faces of at least ~80x80 px. Detection
  // runs on a copy scaled so that its longer side is at most this (0 = never downscale); the
  // shape predictor then runs on the full-resolution image inside the rescaled box, so the
  // landmarks keep full precision. Default 640 keeps a 1080p frame under ~0.2 s.
  int max_detection_side = 640;
  // Extra 2x pyramid-up steps before detection (after the downscale), for faces smaller than
  // ~80 px. Each step costs 4x.
  int upsample = 0;
  // Added to dlib's detection threshold (negative: more faces, more false positives).
  double adjust_threshold = 0.0;
};

// Default model path: Debian's libdlib-data.
inline constexpr const char* kDefaultShapePredictorPath =
    "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";

// Holds the detector and the (~100 MB) shape predictor, loaded once. Move-only. Not thread-safe:
// dlib's detector keeps scratch state, so use one FaceDetector per thread.
class FaceDetector {
 public:
  // Loads the shape predictor model; errors name the path when it is missing or unreadable.
  static Result<FaceDetector> create(const std::string& model_path = kDefaultShapePredictorPath,
                                     const FaceDetectorOptions& options = {});
  FaceDetector(FaceDetector&&) noexcept;
  FaceDetector& operator=(FaceDetector&&) noexcept;
  FaceDetector(const FaceDetector&) = delete;
  FaceDetector& operator=(const FaceDetector&) = delete;
  ~FaceDetector();

  const FaceDetectorOptions& options() const { return options_; }

  // Every face found, each with its box and 68 landmarks, largest box first. An empty vector
  // (not an error) when there is none. Error only on a malformed image.
  Result<std::vector<DetectedFace>> detect_all(const ImageRGB8& image);

  // The 68 landmarks of the largest face. Error "no face found in the WxH image" when there is
  // none, so callers can pass the message on.
  Result<Landmarks68> detect(const ImageRGB8& image);
  // Same, with the box too.
  Result<DetectedFace> detect_largest(const ImageRGB8& image);

  // Many images (e.g. video frames) in one call: entry i is the largest face of images[i], or
  // the "no face" error for that image. Returns an error only on a malformed image.
  Result<std::vector<Result<DetectedFace>>> detect_batch(std::span<const ImageRGB8> images);

  // Runs only the shape predictor inside a known box (e.g. last frame's box in a video, which
  // skips the costly detection). Landmarks are in full-image pixels.
  Result<Landmarks68> fit_landmarks(const ImageRGB8& image, const FaceBox& box) const;

 private:
  struct Impl;
  explicit FaceDetector(std::unique_ptr<Impl> impl, const FaceDetectorOptions& options);
  std::unique_ptr<Impl> impl_;
  FaceDetectorOptions options_;
};

// Checks that pixels.size() == 3 * width * height and both sides are positive.
Status validate_image(const ImageRGB8& image);

}  // namespace facexfer::sfm
