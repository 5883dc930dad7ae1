// The entry of libfacexfer_sfm.so (host/sfm/module.h). Built into the module only, not into the
// facexfer_sfm library that the tests link.
#include "host/sfm/module.h"

namespace {

using namespace facexfer;

Result<std::vector<sfm::DetectedFace>> detect_faces(const std::string& model_path,
                                                    const sfm::FaceDetectorOptions& options,
                                                    const sfm::ImageRGB8& image) {
  FX_ASSIGN_OR_RETURN(sfm::FaceDetector detector, sfm::FaceDetector::create(model_path, options));
  return detector.detect_all(image);
}

Result<sfm::Reconstruction> reconstruct(const std::filesystem::path& video, const sfm::ReconstructOptions& options) {
  return sfm::reconstruct(video, options);
}

const sfm::Module kModule{sfm::kModuleVersion, sizeof(sfm::Module), &reconstruct, &sfm::report_to_json, &detect_faces};

}  // namespace

extern "C" __attribute__((visibility("default"))) const facexfer::sfm::Module* facexfer_sfm_module() {
  return &kModule;
}
