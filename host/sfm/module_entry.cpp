// The entry of libfacexfer_sfm.so (host/sfm/module.h). Built into the module only, not into the
// facexfer_sfm library that the tests link.
#include "host/sfm/module.h"

#include <optional>
#include <string>

namespace {

using namespace facexfer;

// The detector of the last call is kept for the next one with the same model and options:
// `facexfer landmarks` looks at up to eight views of a mesh, and reading the 68-point model
// takes longer than a detection. The command line calls from one thread.
Result<std::vector<sfm::DetectedFace>> detect_faces(const std::string& model_path,
                                                    const sfm::FaceDetectorOptions& options,
                                                    const sfm::ImageRGB8& image) {
  static std::optional<sfm::FaceDetector> kept;
  static std::string kept_path;
  const auto same = [&](const sfm::FaceDetectorOptions& o) {
    return o.max_detection_side == options.max_detection_side && o.upsample == options.upsample &&
           o.adjust_threshold == options.adjust_threshold;
  };
  if (!kept || kept_path != model_path || !same(kept->options())) {
    kept.reset();
    FX_ASSIGN_OR_RETURN(sfm::FaceDetector detector, sfm::FaceDetector::create(model_path, options));
    kept.emplace(std::move(detector));
    kept_path = model_path;
  }
  return kept->detect_all(image);
}

Result<sfm::Reconstruction> reconstruct(const std::filesystem::path& video, const sfm::ReconstructOptions& options) {
  return sfm::reconstruct(video, options);
}

const sfm::Module kModule{sfm::kModuleVersion, sizeof(sfm::Module), &reconstruct, &sfm::report_to_json, &detect_faces};

}  // namespace

extern "C" __attribute__((visibility("default"))) const facexfer::sfm::Module* facexfer_sfm_module() {
  return &kModule;
}
