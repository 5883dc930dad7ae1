// Rig loading from the shared data folders, folder layouts, landmark sidecars, save_rig.
#include <gtest/gtest.h>

#include <chrono>

#include "host/io/gltf.h"
#include "host/io/obj.h"
#include "host/io/rig.h"
#include "tests/common/test_data.h"
#include "tests/io/io_test_util.h"

namespace facexfer {
namespace {

using testing::data_path;
using testing::write_text;

// neutral + delta is the expression file up to float rounding of the subtraction.
float max_abs_diff(const MatrixX3f& a, const MatrixX3f& b) { return (a - b).cwiseAbs().maxCoeff(); }

// The ICT rig is loaded once for the whole suite (~155 MB of OBJ).
class ioRig : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const auto t0 = std::chrono::steady_clock::now();
    auto r = io::load_rig(data_path("ict-facekit"), {}, &ict_source_);
    ict_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_TRUE(r.ok()) << r.status().message();
    ict_ = new Rig(std::move(r).value());
  }
  static void TearDownTestSuite() {
    delete ict_;
    ict_ = nullptr;
  }
  static Rig* ict_;
  static io::RigSource ict_source_;
  static double ict_seconds_;
};
Rig* ioRig::ict_ = nullptr;
io::RigSource ioRig::ict_source_;
double ioRig::ict_seconds_ = 0;

TEST_F(ioRig, IctFolderHas57NamedExpressionsAnd68Landmarks) {
  ASSERT_NE(ict_, nullptr);
  std::printf("[ioRig] ICT FaceKit folder (58 OBJs) loaded in %.2f s\n", ict_seconds_);
  EXPECT_EQ(ict_source_, io::RigSource::kIctFolder);
  EXPECT_EQ(ict_->neutral.num_vertices(), 26719);
  ASSERT_EQ(ict_->num_shapes(), 57u);
  for (const char* name : {"jawOpen", "eyeBlink_L", "mouthSmile_R", "PupilDilate_L", "cheekRaiser_R", "browInnerUp_L"})
    EXPECT_NE(std::find(ict_->names.begin(), ict_->names.end(), name), ict_->names.end()) << name;
  for (const auto& n : ict_->names) EXPECT_EQ(n.find("identity"), std::string::npos) << n;
  EXPECT_TRUE(std::is_sorted(ict_->names.begin(), ict_->names.end()));
  ASSERT_EQ(ict_->landmarks.points.size(), 68u);
  EXPECT_EQ(ict_->landmarks.points[0].vertex, 1225);  // vertex_indices.json idx_to_landmark_verts[0]
  EXPECT_EQ(ict_->landmarks.points[67].vertex, 5966);
  // Deltas are expression - neutral: jawOpen moves the chin down (-Y).
  const auto jaw = std::find(ict_->names.begin(), ict_->names.end(), "jawOpen") - ict_->names.begin();
  const int chin = ict_->landmarks.points[8].vertex;
  EXPECT_LT(ict_->deltas[static_cast<size_t>(jaw)](chin, 1), -0.5f);
  // And they agree with reading the expression file directly.
  auto P = io::read_obj_positions(data_path("ict-facekit/jawOpen.obj"));
  ASSERT_TRUE(P.ok());
  EXPECT_LT(max_abs_diff(ict_->shape(static_cast<size_t>(jaw)), *P), 1e-5f);
  EXPECT_TRUE(validate_rig(*ict_, "ict").ok());
}

TEST_F(ioRig, IctIdentityModesAreDeltasFromTheGenericNeutral) {
  auto ids = io::load_ict_identities(data_path("ict-facekit"));
  ASSERT_TRUE(ids.ok()) << ids.status().message();
  EXPECT_EQ(ids->names, (std::vector<std::string>{"identity000", "identity001", "identity002", "identity003", "identity004"}));
  ASSERT_EQ(ids->deltas.size(), 5u);
  auto P = io::read_obj_positions(data_path("ict-facekit/identity002.obj"));
  ASSERT_TRUE(P.ok());
  ASSERT_NE(ict_, nullptr);
  EXPECT_LT(max_abs_diff(ict_->neutral.V + ids->deltas[2], *P), 1e-5f);
  EXPECT_GT(ids->deltas[0].rowwise().norm().maxCoeff(), 0.1f);
}

// Most ICT expressions move a fraction of the head (a blink moves the lids), so most targets
// are written sparse and the file is much smaller than with dense targets.
TEST_F(ioRig, IctGlbUsesSparseTargetsForMostExpressions) {
  ASSERT_NE(ict_, nullptr);
  io::GltfWriteStats sparse, dense;
  auto a = io::encode_gltf(*ict_, true, "ict.glb", {}, &sparse);
  auto b = io::encode_gltf(*ict_, true, "ict.glb", {.allow_sparse = false}, &dense);
  ASSERT_TRUE(a.ok() && b.ok());
  std::printf("[ioRig] ICT GLB: %d sparse + %d dense targets, %.2f MB (all dense: %.2f MB)\n", sparse.sparse_targets,
              sparse.dense_targets, double(sparse.bytes) / 1e6, double(dense.bytes) / 1e6);
  EXPECT_GT(sparse.sparse_targets, 40);
  EXPECT_LT(sparse.bytes, dense.bytes * 2 / 3);
}

void expect_jeeliz(const char* folder) {
  io::RigSource source;
  auto rig = io::load_rig(data_path(folder), {}, &source);
  ASSERT_TRUE(rig.ok()) << rig.status().message();
  EXPECT_EQ(source, io::RigSource::kJeelizFolder);
  ASSERT_EQ(rig->num_shapes(), 11u);
  for (size_t k = 0; k < 11; ++k) EXPECT_EQ(rig->names[k], io::kJeelizMorphNames[k]) << folder;
  EXPECT_TRUE(rig->landmarks.empty());  // Jeeliz ships none
  // Morphs are in N order, not file-name order (morph_10 sorts before morph_2).
  auto P = io::read_obj_positions(data_path(std::string(folder) + (std::string(folder) == "jeeliz-boy" ? "/morph_10.obj" : "/morph10.obj")));
  ASSERT_TRUE(P.ok());
  EXPECT_LT(max_abs_diff(rig->shape(10), *P), 1e-4f);
}

TEST(ioRigJeeliz, BoyHas11NamedExpressions) { expect_jeeliz("jeeliz-boy"); }
TEST(ioRigJeeliz, FoxHas11NamedExpressions) { expect_jeeliz("jeeliz-fox"); }

// A generic folder: neutral.obj first, else base.obj, else one *neutral*.obj; the rest are
// expressions named by stem, sorted.
TEST(ioRigFolder, GenericFolderFindsTheNeutralAndNamesExpressionsByFile) {
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  const auto dir = testing::temp_dir("rig_generic");
  write_text(dir / "MyNeutralFace.obj", tri);
  write_text(dir / "smile.obj", "v 0 0 1\nv 1 0 0\nv 0 1 0\n");
  write_text(dir / "frown.obj", "v 0 0 -1\nv 1 0 0\nv 0 1 0\n");
  write_text(dir / "notes.txt", "not a mesh");
  io::RigSource source;
  auto rig = io::load_rig(dir, {}, &source);
  ASSERT_TRUE(rig.ok()) << rig.status().message();
  EXPECT_EQ(source, io::RigSource::kObjFolder);
  EXPECT_EQ(rig->names, (std::vector<std::string>{"frown", "smile"}));
  EXPECT_EQ(rig->deltas[1].row(0), Eigen::RowVector3f(0, 0, 1));

  write_text(dir / "base.obj", tri);  // base.obj now wins over *neutral*
  auto f = io::scan_rig_folder(dir);
  ASSERT_TRUE(f.ok()) << f.status().message();
  EXPECT_EQ(f->neutral.filename(), "base.obj");
  EXPECT_EQ(f->names, (std::vector<std::string>{"MyNeutralFace", "frown", "smile"}));

  const auto two = testing::temp_dir("rig_two_neutrals");
  write_text(two / "neutral_a.obj", tri);
  write_text(two / "neutral_b.obj", tri);
  EXPECT_TRUE(testing::error_mentions(io::load_rig(two).status(), {"rig_two_neutrals", "neutral_a.obj", "neutral_b.obj"}));
}

TEST(ioRigFolder, SingleObjIsARigWithoutShapes) {
  io::RigSource source;
  auto rig = io::load_rig(data_path("mediapipe/canonical_face_model.obj"), {}, &source);
  ASSERT_TRUE(rig.ok()) << rig.status().message();
  EXPECT_EQ(source, io::RigSource::kObj);
  EXPECT_EQ(rig->neutral.num_vertices(), 468);
  EXPECT_EQ(rig->num_shapes(), 0u);
}

// A folder holding one OBJ (a scan delivered with its texture) is that mesh, whatever its name.
TEST(ioRigFolder, AFolderWithOneObjIsThatMeshWithoutShapes) {
  const auto dir = testing::temp_dir("rig_one_obj");
  write_text(dir / "Scan_0042.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  write_text(dir / "Scan_0042.jpg", "not an image");
  io::RigSource source;
  auto rig = io::load_rig(dir, {}, &source);
  ASSERT_TRUE(rig.ok()) << rig.status().message();
  EXPECT_EQ(source, io::RigSource::kObjFolder);
  EXPECT_EQ(rig->neutral.num_vertices(), 3);
  EXPECT_EQ(rig->num_shapes(), 0u);
  // A second OBJ that names no neutral makes the folder ambiguous again.
  write_text(dir / "Scan_0043.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_TRUE(testing::error_mentions(io::load_rig(dir).status(), {"rig_one_obj", "neutral", "none found"}));
}

Mesh small_mesh() {
  auto m = io::parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4 3\n", "small.obj");
  EXPECT_TRUE(m.ok());
  return *m;
}

Landmarks some_landmarks() {
  Landmarks lm;
  lm.points.resize(kNumLandmarks);
  for (int i = 0; i < kNumLandmarks; ++i) {
    if (i % 3) {
      lm.points[static_cast<size_t>(i)].vertex = i % 4;
    } else {
      lm.points[static_cast<size_t>(i)].triangle = i % 2;
      lm.points[static_cast<size_t>(i)].bary = Eigen::Vector3f(0.1f, 0.2f, 0.7f);
    }
  }
  return lm;
}

TEST(ioLandmarks, JsonRoundTripKeepsVerticesAndSurfacePoints) {
  const auto dir = testing::temp_dir("landmarks_round_trip");
  const Landmarks lm = some_landmarks();
  ASSERT_TRUE(io::write_landmarks_json(lm, dir / "lm.json").ok());
  auto back = io::read_landmarks_json(dir / "lm.json", small_mesh());
  ASSERT_TRUE(back.ok()) << back.status().message();
  for (size_t i = 0; i < lm.points.size(); ++i) {
    EXPECT_EQ(back->points[i].vertex, lm.points[i].vertex);
    EXPECT_EQ(back->points[i].triangle, lm.points[i].triangle);
    EXPECT_EQ(back->points[i].bary, lm.points[i].bary);
  }
}

TEST(ioLandmarks, PlainArrayOfVertexIndicesIsAccepted) {
  std::string a = "[";
  for (int i = 0; i < kNumLandmarks; ++i) a += std::to_string(i % 4) + (i + 1 < kNumLandmarks ? "," : "]");
  auto lm = io::parse_landmarks_json(a, "plain.json", small_mesh());
  ASSERT_TRUE(lm.ok()) << lm.status().message();
  EXPECT_EQ(lm->points[5].vertex, 1);
  auto wrapped = io::parse_landmarks_json("{\"landmarks\": " + a + "}", "wrapped.json", small_mesh());
  EXPECT_TRUE(wrapped.ok()) << wrapped.status().message();
  EXPECT_TRUE(testing::error_mentions(io::parse_landmarks_json("[1, 2, 3]", "short.json", small_mesh()).status(),
                                      {"short.json", "3 landmarks", "68"}));
}

// <stem>.landmarks.json next to a file is picked up; --landmarks (options.landmarks) wins.
TEST(ioLandmarks, SidecarIsPickedUpAndTheOptionOverridesIt) {
  const auto dir = testing::temp_dir("landmarks_sidecar");
  ASSERT_TRUE(io::write_obj(small_mesh(), dir / "face.obj").ok());
  Landmarks a = some_landmarks(), b = some_landmarks();
  b.points[0] = SurfacePoint{3, -1, Eigen::Vector3f::Zero()};
  ASSERT_TRUE(io::write_landmarks_json(a, dir / "face.landmarks.json").ok());
  ASSERT_TRUE(io::write_landmarks_json(b, dir / "other.json").ok());
  auto with_sidecar = io::load_rig(dir / "face.obj");
  ASSERT_TRUE(with_sidecar.ok()) << with_sidecar.status().message();
  EXPECT_EQ(with_sidecar->landmarks.points[0].triangle, 0);
  io::LoadRigOptions o;
  o.landmarks = dir / "other.json";
  auto overridden = io::load_rig(dir / "face.obj", o);
  ASSERT_TRUE(overridden.ok()) << overridden.status().message();
  EXPECT_EQ(overridden->landmarks.points[0].vertex, 3);
}

TEST(ioRigSave, SaveRigDispatchesOnTheExtension) {
  const auto dir = testing::temp_dir("save_rig");
  Rig rig;
  rig.neutral = small_mesh();
  rig.names = {"up"};
  rig.deltas = {MatrixX3f::Constant(4, 3, 0.5f)};
  rig.landmarks = some_landmarks();
  ASSERT_TRUE(io::save_rig(rig, dir / "r.glb").ok());
  ASSERT_TRUE(io::save_rig(rig, dir / "r.gltf").ok());
  ASSERT_TRUE(io::save_rig(rig, dir / "r.obj").ok());
  EXPECT_TRUE(testing::error_mentions(io::save_rig(rig, dir / "r.fbx"), {"r.fbx", "unsupported"}));
  for (const char* f : {"r.glb", "r.gltf"}) {
    auto back = io::load_rig(dir / f);
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_EQ(back->names, rig.names);
    EXPECT_EQ(back->landmarks.points.size(), 68u);
  }
  auto obj = io::load_rig(dir / "r.obj");
  ASSERT_TRUE(obj.ok());
  EXPECT_EQ(obj->num_shapes(), 0u);
  EXPECT_EQ(obj->neutral.polygon_sizes, (std::vector<int32_t>{4}));
}

}  // namespace
}  // namespace facexfer
