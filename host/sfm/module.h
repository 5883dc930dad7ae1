// The video stage as a module the CLI loads when a command needs it (reconstruct, demo,
// landmarks). OpenCV and dlib pull in about 240 shared libraries (image codecs, GDAL, FFmpeg,
// GStreamer), and loading them took ~0.2 s at every start of the binary, `facexfer --help`
// included; the other commands now start without them. The module (libfacexfer_sfm.so, built
// beside the binary) exports one C function returning this table; the types crossing it are the
// stage's own headers, compiled with the same compiler and standard library.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "host/core/status.h"
#include "host/sfm/face_detector.h"
#include "host/sfm/reconstruct.h"

namespace facexfer::sfm {

// Raised whenever the table or a type in it changes.
inline constexpr int kModuleVersion = 2;  // 2: validate_reconstruct_options left the table (the CLI has its own)

struct Module {
  int version;
  size_t size;  // sizeof(Module) as the module was built
  Result<Reconstruction> (*reconstruct)(const std::filesystem::path& video, const ReconstructOptions& options);
  std::string (*report_to_json)(const ReconstructReport& report);
  // Every face in `image`, largest first, with the shape predictor at `model_path`
  // (FaceDetector::create, then detect_all).
  Result<std::vector<DetectedFace>> (*detect_faces)(const std::string& model_path, const FaceDetectorOptions& options,
                                                    const ImageRGB8& image);
};

// The module's entry point (host/sfm/module_entry.cpp).
inline constexpr const char* kModuleEntry = "facexfer_sfm_module";
inline constexpr const char* kModuleFile = "libfacexfer_sfm.so";

}  // namespace facexfer::sfm
