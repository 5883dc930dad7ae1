#include "host/sfm/face_detector.h"

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/image_transforms.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <utility>

namespace facexfer::sfm {

struct FaceDetector::Impl {
  dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
  dlib::shape_predictor predictor;
};

namespace {

// dlib works on intensities: both the HOG detector and the shape predictor convert RGB to grey
// anyway, so converting once (with dlib's own rule) avoids doing it twice.
dlib::array2d<unsigned char> to_gray(const ImageRGB8& image) {
  dlib::array2d<unsigned char> gray(image.height, image.width);
  const uint8_t* p = image.pixels.data();
  for (int r = 0; r < image.height; ++r) {
    for (int c = 0; c < image.width; ++c, p += 3) {
      dlib::assign_pixel(gray[r][c], dlib::rgb_pixel(p[0], p[1], p[2]));
    }
  }
  return gray;
}

Landmarks68 fit(const dlib::shape_predictor& predictor, const dlib::array2d<unsigned char>& gray,
                const dlib::rectangle& box) {
  const dlib::full_object_detection shape = predictor(gray, box);
  Landmarks68 out;
  for (int i = 0; i < 68; ++i) {
    out[i] = Eigen::Vector2f(static_cast<float>(shape.part(i).x()),
                             static_cast<float>(shape.part(i).y()));
  }
  return out;
}

dlib::rectangle to_dlib(const FaceBox& b) {
  return dlib::rectangle(std::lround(b.x0), std::lround(b.y0), std::lround(b.x1) - 1,
                         std::lround(b.y1) - 1);
}

Status no_face(const ImageRGB8& image) {
  return error("no face found in the " + std::to_string(image.width) + "x" +
               std::to_string(image.height) + " image");
}

}  // namespace

Status validate_image(const ImageRGB8& image) {
  if (image.width <= 0 || image.height <= 0) {
    return error("image has no pixels (" + std::to_string(image.width) + "x" +
                 std::to_string(image.height) + ")");
  }
  const size_t want = size_t{3} * static_cast<size_t>(image.width) * static_cast<size_t>(image.height);
  if (image.pixels.size() != want) {
    return error("RGB8 image " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                 " needs " + std::to_string(want) + " bytes, has " +
                 std::to_string(image.pixels.size()));
  }
  return ok_status();
}

FaceDetector::FaceDetector(std::unique_ptr<Impl> impl, const FaceDetectorOptions& options)
    : impl_(std::move(impl)), options_(options) {}
FaceDetector::FaceDetector(FaceDetector&&) noexcept = default;
FaceDetector& FaceDetector::operator=(FaceDetector&&) noexcept = default;
FaceDetector::~FaceDetector() = default;

Result<FaceDetector> FaceDetector::create(const std::string& model_path,
                                          const FaceDetectorOptions& options) {
  if (options.max_detection_side < 0 || options.upsample < 0 || options.upsample > 3) {
    return error("face detector options: max_detection_side must be >= 0 and upsample 0..3");
  }
  std::error_code ec;
  if (!std::filesystem::is_regular_file(model_path, ec)) {
    return error("dlib shape predictor model not found: " + model_path +
                 " (Debian: apt-get install libdlib-data)");
  }
  auto impl = std::make_unique<Impl>();
  try {
    dlib::deserialize(model_path) >> impl->predictor;
  } catch (const std::exception& e) {
    return error("reading dlib shape predictor " + model_path + ": " + e.what());
  }
  if (impl->predictor.num_parts() != 68) {
    return error("dlib model " + model_path + " predicts " +
                 std::to_string(impl->predictor.num_parts()) + " points, not 68");
  }
  return FaceDetector(std::move(impl), options);
}

Result<std::vector<DetectedFace>> FaceDetector::detect_all(const ImageRGB8& image) {
  FX_RETURN_IF_ERROR(validate_image(image));
  std::vector<DetectedFace> faces;
  try {
    const dlib::array2d<unsigned char> gray = to_gray(image);

    // Detect on a downscaled (then optionally pyramid-upsampled) copy; `scale` maps its pixels
    // back to the full image.
    double scale = 1.0;  // only decides the size of the copy
    const int longer = std::max(image.width, image.height);
    dlib::array2d<unsigned char> small;
    const dlib::array2d<unsigned char>* detect_on = &gray;
    if (options_.max_detection_side > 0 && longer > options_.max_detection_side) {
      scale = static_cast<double>(longer) / options_.max_detection_side;
      small.set_size(std::max(1L, std::lround(image.height / scale)),
                     std::max(1L, std::lround(image.width / scale)));
      dlib::resize_image(gray, small, dlib::interpolate_bilinear());
      detect_on = &small;
    }
    for (int i = 0; i < options_.upsample; ++i) {
      dlib::array2d<unsigned char> up;
      dlib::pyramid_up(*detect_on, up, dlib::pyramid_down<2>());
      dlib::swap(small, up);
      detect_on = &small;
    }

    std::vector<std::pair<double, dlib::rectangle>> dets;
    impl_->detector(*detect_on, dets, options_.adjust_threshold);
    // Box edges map back by the actual per-axis ratio of the resize (rounding makes it differ
    // slightly from `scale`).
    const double sx = static_cast<double>(image.width) / detect_on->nc();
    const double sy = static_cast<double>(image.height) / detect_on->nr();
    for (const auto& [score, r] : dets) {
      DetectedFace f;
      f.score = score;
      f.box.x0 = static_cast<float>(std::max(0.0, r.left() * sx));
      f.box.y0 = static_cast<float>(std::max(0.0, r.top() * sy));
      f.box.x1 = static_cast<float>(std::min<double>(image.width, (r.right() + 1) * sx));
      f.box.y1 = static_cast<float>(std::min<double>(image.height, (r.bottom() + 1) * sy));
      f.landmarks = fit(impl_->predictor, gray, to_dlib(f.box));
      faces.push_back(f);
    }
  } catch (const std::exception& e) {
    return error(std::string("dlib face detection failed: ") + e.what());
  }
  // Largest first; ties (identical areas) by the higher score, then left to right, so the
  // order is deterministic.
  std::stable_sort(faces.begin(), faces.end(), [](const DetectedFace& a, const DetectedFace& b) {
    if (a.box.area() != b.box.area()) return a.box.area() > b.box.area();
    if (a.score != b.score) return a.score > b.score;
    return a.box.x0 < b.box.x0;
  });
  return faces;
}

Result<DetectedFace> FaceDetector::detect_largest(const ImageRGB8& image) {
  FX_ASSIGN_OR_RETURN(std::vector<DetectedFace> faces, detect_all(image));
  if (faces.empty()) return no_face(image);
  return faces.front();
}

Result<Landmarks68> FaceDetector::detect(const ImageRGB8& image) {
  FX_ASSIGN_OR_RETURN(DetectedFace face, detect_largest(image));
  return face.landmarks;
}

Result<std::vector<Result<DetectedFace>>> FaceDetector::detect_batch(
    std::span<const ImageRGB8> images) {
  std::vector<Result<DetectedFace>> out;
  out.reserve(images.size());
  for (size_t i = 0; i < images.size(); ++i) {
    FX_RETURN_IF_ERROR(validate_image(images[i]).with_context("image " + std::to_string(i)));
    out.push_back(detect_largest(images[i]));
  }
  return out;
}

Result<Landmarks68> FaceDetector::fit_landmarks(const ImageRGB8& image, const FaceBox& box) const {
  FX_RETURN_IF_ERROR(validate_image(image));
  if (!(box.x1 > box.x0 && box.y1 > box.y0)) return error("fit_landmarks: empty face box");
  try {
    return fit(impl_->predictor, to_gray(image), to_dlib(box));
  } catch (const std::exception& e) {
    return error(std::string("dlib shape predictor failed: ") + e.what());
  }
}

}  // namespace facexfer::sfm
