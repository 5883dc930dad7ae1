// `facexfer transfer` as a user runs it: the built binary, its exit codes, its messages, and
// that a failed run leaves no output file.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <tuple>

#include "host/core/file_util.h"
#include "host/io/texture.h"
#include "host/core/instance.h"
#include "host/io/gltf.h"
#include "host/io/obj.h"
#include "host/io/landmarks_json.h"
#include "host/io/rig.h"
#include "tests/common/skinned_character.h"
#include "tests/common/test_data.h"
#include "tests/transfer/far_person.h"
#include "host/mapping/mapping_io.h"
#include "host/transfer/gltf_animation.h"
#include "host/transfer/transfer_rig.h"
#include "tests/transfer/assets.h"
#include "tests/transfer/test_mappings.h"

namespace facexfer {
namespace {

namespace fs = std::filesystem;
using testing::data_path;

struct CliRun {
  int code = -1;
  std::string output;  // stdout and stderr
};

// `facexfer COMMAND ...`; run() is `facexfer transfer ...`.
CliRun run_command(const std::string& arguments) {
  static int counter = 0;
  const fs::path log = testing::temp_dir("cli-log-" + std::to_string(counter++)) / "out.txt";
  const std::string cmd = (testing::binary_dir() / "facexfer").string() + " " + arguments + " > " +
                          log.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  r.output = ss.str();
  return r;
}
CliRun run(const std::string& arguments) { return run_command("transfer " + arguments); }

std::string ict() { return data_path("ict-facekit").string(); }
std::string ict_neutral() {
  return data_path("ict-facekit/generic_neutral_mesh.obj").string() + " --target-landmarks " +
         data_path("ict-facekit/vertex_indices.json").string();
}

// A mapping file of `mesh` onto itself (tests/transfer/test_mappings.h), with the fields the
// mapping file checks.
fs::path write_copy_mapping(const Mesh& mesh, const Landmarks& landmarks, const std::string& name) {
  Mapping m = testing::copy_mapping(mesh, landmarks, Eigen::Matrix3f::Identity());
  m.num_source_triangles = mesh.num_faces();
  m.source_topology_hash = m.target_topology_hash = mapping::topology_hash(mesh);
  const fs::path p = testing::temp_dir("mapping-" + name) / (name + ".fxmap");
  const Status s = mapping::write_mapping(m, p);
  EXPECT_TRUE(s.ok()) << s.message();
  return p;
}

TEST(TransferCli, MissingTargetIsAUsageError) {
  const fs::path out = testing::temp_dir("missing-target") / "out.glb";
  const CliRun r = run("--source " + ict() + " -o " + out.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--target"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST(TransferCli, BadOptionsAreUsageErrorsNamingTheOption) {
  const fs::path out = testing::temp_dir("bad-options") / "out.glb";
  CliRun r = run("--source " + ict() + " --target " + ict_neutral() + " --smooth-levels 0 -o " + out.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("levels"), std::string::npos) << r.output;
  r = run("--source " + ict() + " --target " + ict_neutral() + " --smooth-lambda much -o " + out.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--smooth-lambda"), std::string::npos) << r.output;
  r = run("--source " + ict() + " --target " + ict_neutral() + " -o " + (out.parent_path() / "out.obj").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find(".glb"), std::string::npos) << r.output;
  r = run("--source " + ict() + " --target " + ict_neutral() + " --frobnicate -o " + out.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--frobnicate"), std::string::npos) << r.output;
  r = run("--source " + ict() + " --target " + ict_neutral() + " --fit-lids --no-fit-lids -o " + out.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--fit-lids and --no-fit-lids"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out.parent_path() / "out.obj"));
}

TEST(TransferCli, MissingSourceNamesTheFile) {
  const fs::path out = testing::temp_dir("missing-source") / "out.glb";
  const CliRun r = run("--source /no/such/rig.glb --target " + ict_neutral() + " -o " + out.string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("/no/such/rig.glb"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST(TransferCli, AMeshWithoutTrianglesIsNamedBeforeAnyLandmarkSearch) {
  // Points alone (an OBJ of v lines): said as such, not as a failed render of the face.
  const fs::path dir = testing::temp_dir("no-triangles");
  const fs::path points = dir / "points.obj";
  {
    std::ofstream f(points);
    f << "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  }
  for (const std::string& command : {"transfer --source " + ict() + " --target " + points.string() + " -o " +
                                         (dir / "out.glb").string(),
                                     "map " + ict() + " " + points.string() + " -o " + (dir / "out.map").string()}) {
    const CliRun r = run_command(command);
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find(points.string() + ": the mesh has no triangles (3 vertices, no faces)"), std::string::npos)
        << r.output;
    EXPECT_EQ(r.output.find("landmarks"), std::string::npos) << r.output;
  }
  EXPECT_FALSE(fs::exists(dir / "out.glb"));
  EXPECT_FALSE(fs::exists(dir / "out.map"));
}

TEST(TransferCli, TargetWithoutLandmarksNamesTheFileAndTheWayOut) {
  // The shared MediaPipe mesh has no sidecar beside it (its landmarks live in tests/data).
  const std::string target = data_path("mediapipe/canonical_face_model.obj").string();
  const fs::path out = testing::temp_dir("no-landmarks") / "out.glb";
  const CliRun r = run("--source " + ict() + " --target " + target + " --no-find-landmarks -o " + out.string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("--target " + target + ": no landmarks found"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--target-landmarks FILE"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("facexfer landmarks"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("finding them"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

// Without --no-find-landmarks a face without landmarks gets them found as `facexfer landmarks`
// finds them: dlib finds MediaPipe's face on its render, and no face on the fox's.
TEST(TransferCli, LandmarksAreFoundForAFaceWithoutThem) {
  const std::string target = data_path("mediapipe/canonical_face_model.obj").string();
  const fs::path out = testing::temp_dir("find-landmarks") / "out.glb";
  const CliRun r = run("--source " + ict() + " --target " + target + " --shapes jawOpen,eyeBlink_L -o " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find(target + " has no landmarks: finding them"), std::string::npos) << r.output;
  auto back = io::read_gltf(out);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->landmarks.points.size(), 68u);
  EXPECT_EQ(back->names, (std::vector<std::string>{"jawOpen", "eyeBlink_L"}));
  // They are the points `facexfer landmarks` finds: tests/data/landmarks/mediapipe.landmarks.json
  // was made by that command (and checked on its render, README there), so they match it.
  auto made = io::load_rig(target, {.landmarks = testing::source_dir() / "tests/data/landmarks/mediapipe.landmarks.json"});
  ASSERT_TRUE(made.ok()) << made.status().message();
  double worst = 0;
  for (int i = 0; i < kNumLandmarks; ++i)
    worst = std::max<double>(worst, (landmark_position(back->neutral, back->landmarks.points[i]) -
                                     landmark_position(made->neutral, made->landmarks.points[i])).norm());
  EXPECT_LT(worst, 1e-4) << "a found landmark differs from the command's by " << worst;

  const std::string fox = data_path("jeeliz-fox/base.obj").string();
  const fs::path fox_out = testing::temp_dir("find-landmarks-fox") / "out.glb";
  const CliRun f = run("--source " + ict() + " --target " + fox + " -o " + fox_out.string());
  EXPECT_EQ(f.code, 1) << f.output;
  EXPECT_NE(f.output.find("no face found"), std::string::npos) << f.output;
  EXPECT_NE(f.output.find("--target " + fox + ": no landmarks found"), std::string::npos) << f.output;
  EXPECT_NE(f.output.find("--target-landmarks FILE"), std::string::npos) << f.output;
  EXPECT_FALSE(fs::exists(fox_out));
}

// A target that looks another way (Lee Perry-Smith turned to Z up, looking along -Y) gets its
// landmarks found in another view (facexfer landmarks), and then the same morphs as the upright
// face, turned with it: the mapping and the transfer see the faces through their landmarks only.
TEST(TransferCli, ATurnedTargetGetsTheTurnedMorphs) {
  const fs::path dir = testing::temp_dir("turned-target");
  auto upright = io::read_obj(data_path("lee-perry-smith/LeePerrySmith.obj"));
  ASSERT_TRUE(upright.ok()) << upright.status().message();
  Eigen::Matrix3f R;  // +Z -> -Y, +Y -> +Z
  R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  Mesh turned = *upright;
  turned.V = upright->V * R.transpose();
  ASSERT_TRUE(io::write_obj(*upright, dir / "upright.obj").ok());  // both without a sidecar, and
  ASSERT_TRUE(io::write_obj(turned, dir / "turned.obj").ok());     // written the same way
  const std::string shapes = " --shapes jawOpen,eyeBlink_L,mouthSmile_R -o ";
  const CliRun a = run("--source " + ict() + " --target " + (dir / "upright.obj").string() + shapes +
                       (dir / "upright.glb").string());
  ASSERT_EQ(a.code, 0) << a.output;
  const CliRun b = run("--source " + ict() + " --target " + (dir / "turned.obj").string() + shapes +
                       (dir / "turned.glb").string());
  ASSERT_EQ(b.code, 0) << b.output;
  EXPECT_NE(b.output.find("found one with --front 0,-1,0 --up 0,0,1"), std::string::npos) << b.output;
  auto ra = io::read_gltf(dir / "upright.glb");
  auto rb = io::read_gltf(dir / "turned.glb");
  ASSERT_TRUE(ra.ok() && rb.ok());
  ASSERT_EQ(ra->deltas.size(), 3u);
  ASSERT_EQ(rb->deltas.size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    const MatrixX3f back = rb->deltas[k] * R;  // turned back
    const float largest = ra->deltas[k].rowwise().norm().maxCoeff();
    const float worst = (back - ra->deltas[k]).rowwise().norm().maxCoeff();
    std::printf("%s: turned vs upright, worst %.3g of the largest displacement %.3g\n", ra->names[k].c_str(), worst,
                largest);
    EXPECT_GT(largest, 0.0f);
    EXPECT_LE(worst, 1e-3f * largest) << ra->names[k];
  }
}

// --cut-mouth: a welded mouth (the far person's remeshed face, written as OBJ + landmarks) gets a
// hint without it and is cut with it, the GLB holding the copies; an open one (ICT FaceKit) gets
// no hint and is left as it is, said so; with
// --mapping (a mapping of the uncut mesh) it is a usage error, nothing written.
TEST(TransferCli, CutMouthCutsAWeldedMouthAndLeavesAnOpenOne) {
  const fs::path dir = testing::temp_dir("cut-mouth");
  auto target = testing::far_person(5000, false);
  ASSERT_TRUE(target.ok()) << target.status().message();
  ASSERT_TRUE(io::write_obj(target->rig.neutral, dir / "person.obj").ok());
  ASSERT_TRUE(io::write_landmarks_json(target->rig.landmarks, dir / "person.landmarks.json").ok());
  // Without the option the welded mouth gets a hint, with it the cut.
  CliRun r = run("--source " + ict() + " --target " + (dir / "person.obj").string() + " --shapes jawOpen -o " +
                 (dir / "welded.glb").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("are one surface: shapes that open the jaw stretch it; --cut-mouth"), std::string::npos)
      << r.output;
  r = run("--source " + ict() + " --target " + (dir / "person.obj").string() + " --shapes jawOpen --cut-mouth -o " +
          (dir / "cut.glb").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("cut the mouth open along the inner lips"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("are one surface"), std::string::npos) << r.output;
  auto cut = io::load_rig(dir / "cut.glb");
  ASSERT_TRUE(cut.ok()) << cut.status().message();
  EXPECT_GT(cut->neutral.num_vertices(), target->rig.neutral.num_vertices());
  EXPECT_EQ(cut->neutral.num_faces(), target->rig.neutral.num_faces());

  r = run("--source " + ict() + " --target " + ict_neutral() + " --shapes jawOpen --cut-mouth -o " +
          (dir / "open.glb").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("apart already; nothing cut"), std::string::npos) << r.output;
  r = run("--source " + ict() + " --target " + ict_neutral() + " --shapes jawOpen -o " + (dir / "open2.glb").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.output.find("are one surface"), std::string::npos) << r.output;
  auto open = io::load_rig(dir / "open.glb");
  ASSERT_TRUE(open.ok()) << open.status().message();
  EXPECT_EQ(open->neutral.num_vertices(), testing::shared_rig("ict-facekit").neutral.num_vertices());

  r = run("--source " + ict() + " --target " + ict_neutral() + " --cut-mouth --mapping " +
          (dir / "any.fxmap").string() + " -o " + (dir / "never.glb").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--cut-mouth with --mapping"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "never.glb"));
}

// Lee Perry-Smith with the landmarks `facexfer landmarks` finds untextured: its inner lip points
// lie on the upper lip's fold, so their gaps are not measured, and the command says which pairs
// and what to do, instead of flagging jawOpen's mouth as not opening; no hint to cut the mouth
// (the mesh parts the lips). With the textured landmarks the message is not there.
TEST(TransferCli, SaysWhichLipLandmarksLieOnOneLip) {
  const fs::path dir = testing::temp_dir("one-lip");
  const std::string lps = testing::data_path("lee-perry-smith/LeePerrySmith.obj").string();
  const fs::path sidecars = testing::source_dir() / "tests/data/landmarks";
  CliRun r = run("--source " + ict() + " --target " + lps + " --target-landmarks " +
                 (sidecars / "lee-perry-smith.untextured.landmarks.json").string() + " --shapes jawOpen -o " +
                 (dir / "found.glb").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("the lip landmarks 61/67, 62/66, 63/65 of " + lps + " lie on one lip"), std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("LOOK"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("are one surface"), std::string::npos) << r.output;
  r = run("--source " + ict() + " --target " + lps + " --target-landmarks " +
          (sidecars / "lee-perry-smith.landmarks.json").string() + " --shapes jawOpen -o " + (dir / "textured.glb").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.output.find("lie on one lip"), std::string::npos) << r.output;
}

// A face chosen by --target-meshes out of a glTF with two meshes (Lee Perry-Smith and a moved
// copy), without landmarks: `landmarks` is run on the chosen mesh too, so the points it finds
// index that mesh's triangles (it had read both meshes, and the reply named triangle 29,810 of
// the chosen mesh's 17,672). Both `transfer` and `map` find them.
TEST(TransferCli, LandmarksAreFoundOnTheChosenMeshes) {
  const fs::path dir = testing::temp_dir("chosen-meshes");
  CliRun r = run_command("convert " + testing::data_path("lee-perry-smith/LeePerrySmith.obj").string() + " -o " +
                         (dir / "one.gltf").string());
  ASSERT_EQ(r.code, 0) << r.output;
  auto text = io::read_file(dir / "one.gltf");
  ASSERT_TRUE(text.ok());
  nlohmann::json j = nlohmann::json::parse(*text);
  nlohmann::json copy = j["meshes"][0];
  copy["name"] = "copy";
  j["meshes"].push_back(copy);
  j["nodes"].push_back({{"name", "copy"}, {"mesh", 1}, {"translation", {0.5, 0, 0}}});
  j["scenes"][0]["nodes"].push_back(1);
  std::ofstream(dir / "two.gltf") << j.dump();
  // The face alone (by default the file would come back whole, the copy beside it).
  r = run("--cpu --source " + ict() + " --target " + (dir / "two.gltf").string() +
          " --target-meshes face --no-keep-scene --shapes jawOpen -o " + (dir / "out.glb").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("has no landmarks: finding them"), std::string::npos) << r.output;
  auto out = io::load_rig(dir / "out.glb");
  ASSERT_TRUE(out.ok()) << out.status().message();
  EXPECT_EQ(out->neutral.num_vertices(), 8838);
  EXPECT_EQ(out->landmarks.points.size(), size_t(kNumLandmarks));
  r = run_command("map " + ict() + " " + (dir / "two.gltf").string() + " --target-meshes face -o " + (dir / "m.fxmap").string());
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir / "m.fxmap"));
}

// Lee Perry-Smith as dir/head.obj with two materials, left and right (Kd 1 0.8 0.8), in 30
// interleaved runs of 300 faces, both showing Map-COL.jpg (dir/head.mtl).
void write_two_material_head(const fs::path& dir) {
  const fs::path col = testing::data_path("lee-perry-smith/Map-COL.jpg");
  auto text = io::read_file(testing::data_path("lee-perry-smith/LeePerrySmith.obj"));
  ASSERT_TRUE(text.ok()) << text.status().message();
  std::string obj = "mtllib head.mtl\n", line;
  std::istringstream in(*text);
  int faces = 0, runs = 0;
  while (std::getline(in, line)) {
    if (line.rfind("f ", 0) == 0 && faces++ % 300 == 0) obj += (runs++ % 2 ? "usemtl right\n" : "usemtl left\n");
    obj += line + "\n";
  }
  std::ofstream(dir / "head.obj") << obj;
  std::ofstream(dir / "head.mtl") << "newmtl left\nmap_Kd " << col.string() << "\nnewmtl right\nKd 1 0.8 0.8\nmap_Kd "
                                  << col.string() << "\n";
}

// `landmarks` renders a mesh with its own colour map: on the two-material head it finds what it
// finds on Lee Perry-Smith given --texture Map-COL.jpg (the textured sidecar), within 1 % of the
// eye-corner distance (measured here: the same points).
TEST(TransferCli, LandmarksSeeTheMeshsOwnColourMap) {
  const fs::path dir = testing::temp_dir("own-colour-map");
  write_two_material_head(dir);
  const CliRun r = run_command("landmarks " + (dir / "head.obj").string() + " -o " + (dir / "found.json").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("landmarks: textured with the mesh's Map-COL.jpg"), std::string::npos) << r.output;
  auto mesh = io::read_obj(dir / "head.obj");
  ASSERT_TRUE(mesh.ok());
  auto found = io::read_landmarks_json(dir / "found.json", *mesh);
  auto sidecar = io::read_landmarks_json(testing::source_dir() / "tests/data/landmarks/lee-perry-smith.landmarks.json", *mesh);
  ASSERT_TRUE(found.ok()) << found.status().message();
  ASSERT_TRUE(sidecar.ok()) << sidecar.status().message();
  const MatrixX3f a = landmark_positions(*mesh, *found), b = landmark_positions(*mesh, *sidecar);
  const float eyes = (b.row(36) - b.row(45)).norm();
  EXPECT_LT((a - b).rowwise().norm().maxCoeff(), 0.01f * eyes);
}

// The target's look reaches the output: --texture gives a scan its colour map, and a target
// whose OBJ names a material library keeps its materials, here two whose runs interleave (30
// runs of 300 faces, write_two_material_head) over one shared image. The morphs and landmarks
// are the same as without materials; a --texture that is not an image, or one for a mesh with
// materials, fails naming the file and leaves no output.
TEST(TransferCli, TheTargetsMaterialsAndATextureReachTheOutput) {
  const fs::path dir = testing::temp_dir("materials");
  const fs::path lps = testing::data_path("lee-perry-smith/LeePerrySmith.obj");
  const fs::path col = testing::data_path("lee-perry-smith/Map-COL.jpg");
  const std::string lm = " --target-landmarks " + (testing::source_dir() / "tests/data/landmarks/lee-perry-smith.landmarks.json").string();
  const std::string common = "--cpu --source " + ict() + " --shapes jawOpen,eyeBlink_L" + lm;
  CliRun r = run(common + " --target " + lps.string() + " --texture " + col.string() + " -o " + (dir / "textured.glb").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("the output keeps the target's 1 material (Map-COL), 1 texture image"), std::string::npos) << r.output;
  auto textured = io::load_rig(dir / "textured.glb");
  ASSERT_TRUE(textured.ok()) << textured.status().message();
  auto jpeg = io::read_file(col);
  ASSERT_TRUE(jpeg.ok());
  ASSERT_TRUE(textured->neutral.has_materials());
  ASSERT_EQ(textured->neutral.images.size(), 1u);
  EXPECT_EQ(textured->neutral.images[0].mime_type, "image/jpeg");
  EXPECT_EQ(textured->neutral.images[0].bytes, *jpeg);
  EXPECT_EQ(textured->neutral.materials[0].base_color_texture.image, 0);

  // The same head as two materials in interleaved runs, from an MTL library.
  write_two_material_head(dir);
  r = run(common + " --target " + (dir / "head.obj").string() + " -o " + (dir / "two.glb").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("the output keeps the target's 2 materials (left, right), 1 texture image"), std::string::npos)
      << r.output;
  auto two = io::load_rig(dir / "two.glb");
  ASSERT_TRUE(two.ok()) << two.status().message();
  const Mesh& m = two->neutral;
  ASSERT_EQ(m.materials.size(), 2u);
  EXPECT_EQ(m.materials[1].name, "right");
  EXPECT_FLOAT_EQ(m.materials[1].base_color[1], 0.8f);
  ASSERT_EQ(m.images.size(), 1u);  // one image, shared
  EXPECT_EQ(m.images[0].bytes, *jpeg);
  EXPECT_EQ(m.num_faces(), textured->neutral.num_faces());
  EXPECT_TRUE(std::is_sorted(m.face_material.begin(), m.face_material.end()));  // one primitive each
  EXPECT_EQ(m.V, textured->neutral.V);
  ASSERT_EQ(two->names, textured->names);
  for (size_t k = 0; k < two->num_shapes(); ++k) EXPECT_EQ(two->deltas[k], textured->deltas[k]) << two->names[k];
  EXPECT_TRUE(landmark_positions(m, two->landmarks).isApprox(landmark_positions(textured->neutral, textured->landmarks), 1e-6f));
  // A performance as OBJ frames: one library and image beside them, named by every frame.
  std::ofstream(dir / "perf.csv") << "time,jawOpen,eyeBlink_L\n0,0,0\n0.1,1,0.5\n";
  r = run(common + " --target " + (dir / "head.obj").string() + " --frames " + (dir / "perf.csv").string() +
          " --sequence-obj " + (dir / "seq").string() + " -o " + (dir / "perf.glb").string());
  ASSERT_EQ(r.code, 0) << r.output;
  auto seq_jpeg = io::read_file(dir / "seq/Map-COL.jpg");
  ASSERT_TRUE(seq_jpeg.ok()) << seq_jpeg.status().message();
  EXPECT_EQ(*seq_jpeg, *jpeg);
  auto head = io::read_obj(dir / "head.obj");
  ASSERT_TRUE(head.ok());
  for (const char* frame : {"seq/frame_00000.obj", "seq/frame_00001.obj"}) {
    auto f = io::read_obj(dir / frame);
    ASSERT_TRUE(f.ok()) << f.status().message();
    ASSERT_EQ(f->materials.size(), 2u) << frame;
    EXPECT_EQ(f->face_material, head->face_material) << frame;  // the target's own order
    ASSERT_EQ(f->images.size(), 1u);
  }
  // `render` lays the output's own colour map over it (both materials show the one image).
  for (const char* glb : {"textured.glb", "two.glb"}) {
    const CliRun v = run_command("render " + (dir / glb).string() + " --size 64 -o " + (dir / (std::string(glb) + ".png")).string());
    ASSERT_EQ(v.code, 0) << v.output;
    EXPECT_NE(v.output.find("textured with the mesh's Map-COL.jpg"), std::string::npos) << v.output;
  }

  // Bad --texture: not an image; a mesh with its own materials.
  for (const auto& [texture, target, says] :
       {std::tuple{lps.string(), lps.string(), std::string("not a PNG or JPEG")},
        std::tuple{col.string(), (dir / "head.obj").string(), std::string("has materials of its own (left, right)")}}) {
    const fs::path out = dir / "bad.glb";
    r = run(common + " --target " + target + " --texture " + texture + " -o " + out.string());
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find("--texture"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(says), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out));
  }
}

// The rigid parts are on by default and say so; --no-rigid-parts leaves the parts to bend, and
// the Jeeliz boy's jawOpen then tears its teeth rows: more than twice the flipped triangles in
// the summary table (measured 71 and 331; rigid_parts_test has the figures).
TEST(TransferCli, SaysWhichPartsMovedRigidlyAndNoRigidPartsTurnsThemOff) {
  const fs::path dir = testing::temp_dir("rigid-parts");
  const std::string boy = testing::data_path("jeeliz-boy").string();
  const std::string sidecar = (testing::source_dir() / "tests/data/landmarks/jeeliz-boy.landmarks.json").string();
  auto flips = [](const std::string& output) {  // jawOpen's row of the summary table
    const size_t at = output.find("\njawOpen ");
    return at == std::string::npos ? -1L : std::stol(output.substr(at + 9));
  };
  const CliRun rigid = run("--source " + ict() + " --target " + boy + " --target-landmarks " + sidecar +
                           " --shapes jawOpen -o " + (dir / "rigid.glb").string());
  ASSERT_EQ(rigid.code, 0) << rigid.output;
  EXPECT_NE(rigid.output.find("[transfer] rigid parts: "), std::string::npos) << rigid.output;
  const CliRun bent = run("--source " + ict() + " --target " + boy + " --target-landmarks " + sidecar +
                          " --shapes jawOpen --no-rigid-parts -o " + (dir / "bent.glb").string());
  ASSERT_EQ(bent.code, 0) << bent.output;
  EXPECT_EQ(bent.output.find("rigid parts:"), std::string::npos) << bent.output;
  ASSERT_GE(flips(rigid.output), 0) << rigid.output;
  EXPECT_GT(flips(bent.output), 2 * flips(rigid.output)) << bent.output;
}

TEST(TransferCli, SeamCopiesMoveAlikeAndNoWeldSeamsLetsThemPart) {
  // The Jeeliz boy comes in 655 pieces cut along its UV seams: 2,108 of its 13,087 vertices are
  // copies at the place of another. Welded, every copy moves as its vertex does; each on its
  // own, the copies part (the mesh opens along its seams).
  const fs::path dir = testing::temp_dir("seams");
  const std::string boy = testing::data_path("jeeliz-boy").string();
  const std::string sidecar = (testing::source_dir() / "tests/data/landmarks/jeeliz-boy.landmarks.json").string();
  // The largest distance between two copies of one point in any shape, over the largest displacement.
  auto parting = [](const fs::path& glb) {
    auto r = io::load_rig(glb);
    EXPECT_TRUE(r.ok()) << r.status().message();
    if (!r.ok()) return -1.0;
    std::map<std::tuple<float, float, float>, int32_t> first;
    double apart = 0, largest = 0;
    for (const MatrixX3f& d : r->deltas) {
      largest = std::max(largest, double(d.rowwise().norm().maxCoeff()));
      first.clear();
      for (Eigen::Index v = 0; v < r->neutral.V.rows(); ++v) {
        const auto key = std::make_tuple(r->neutral.V(v, 0), r->neutral.V(v, 1), r->neutral.V(v, 2));
        const auto [it, fresh] = first.emplace(key, static_cast<int32_t>(v));
        if (!fresh) apart = std::max(apart, double((d.row(v) - d.row(it->second)).norm()));
      }
    }
    return largest > 0 ? apart / largest : -1.0;
  };
  const std::string common = "--source " + ict() + " --target " + boy + " --target-landmarks " + sidecar +
                             " --shapes jawOpen,eyeBlink_L,mouthSmile_L --smooth";
  const CliRun welded = run(common + " -o " + (dir / "welded.glb").string());
  ASSERT_EQ(welded.code, 0) << welded.output;
  EXPECT_NE(welded.output.find("[transfer] seams: 2108 of the target's 13087 vertices are copies"), std::string::npos)
      << welded.output;
  const CliRun apart = run(common + " --no-weld-seams -o " + (dir / "apart.glb").string());
  ASSERT_EQ(apart.code, 0) << apart.output;
  EXPECT_EQ(apart.output.find("seams:"), std::string::npos) << apart.output;
  const double w = parting(dir / "welded.glb"), a = parting(dir / "apart.glb");
  std::printf("Jeeliz boy: copies of one point apart by %.4f of the largest displacement welded, %.4f not\n", w, a);
  EXPECT_EQ(w, 0.0);
  EXPECT_GT(a, 0.01);  // measured: 0.1878
}

// The options of a transfer onto the head of a skinned Lee Perry-Smith (skinned_character.h),
// with the head's landmark sidecar.
std::string onto_character_head(const fs::path& character, const std::string& shapes) {
  return "--source " + ict() + " --target " + character.string() + " --target-meshes head --target-landmarks " +
         (testing::source_dir() / "tests/data/landmarks/lee-perry-smith.landmarks.json").string() + " --shapes " + shapes;
}

TEST(TransferCli, ACharactersFileComesBackWholeUnlessAskedNot) {
  // Lee Perry-Smith skinned to a neck joint beside a body mesh (tests/common/skinned_character.h).
  const fs::path dir = testing::temp_dir("keep-scene");
  auto face = io::load_rig(data_path("lee-perry-smith/LeePerrySmith.obj"));
  ASSERT_TRUE(face.ok()) << face.status().message();
  const fs::path character = dir / "character.glb";
  ASSERT_EQ(testing::write_skinned_character(*face, character), "");
  // info tells what transfer will keep.
  const CliRun info = run_command("info " + character.string() + " --meshes head");
  ASSERT_EQ(info.code, 0) << info.output;
  EXPECT_NE(info.output.find("scene           1 skin, 1 mesh left out"), std::string::npos) << info.output;
  const std::string common = onto_character_head(character, "jawOpen,eyeBlink_L");
  const CliRun kept = run(common + " -o " + (dir / "kept.glb").string());
  ASSERT_EQ(kept.code, 0) << kept.output;
  EXPECT_NE(kept.output.find("kept the scene of " + character.string() + ": 1 mesh given the morph targets"),
            std::string::npos) << kept.output;
  tinygltf::Model m;
  ASSERT_TRUE(io::load_gltf_model(dir / "kept.glb", m).ok());
  EXPECT_EQ(m.skins.size(), 1u);
  EXPECT_EQ(m.meshes.size(), 2u);
  EXPECT_EQ(m.animations.size(), 1u);
  EXPECT_EQ(m.meshes[0].primitives[0].targets.size(), 2u);
  EXPECT_TRUE(m.meshes[0].primitives[0].attributes.count("JOINTS_0"));
  // The head, read alone, carries its landmarks (the sidecar's): a later run needs no search.
  EXPECT_NE(kept.output.find("(2 morph targets, 68 landmarks)"), std::string::npos) << kept.output;
  {
    auto head = io::read_gltf(dir / "kept.glb", {"head"});
    ASSERT_TRUE(head.ok()) << head.status().message();
    auto sidecar = io::read_landmarks_json(testing::source_dir() / "tests/data/landmarks/lee-perry-smith.landmarks.json",
                                           head->neutral);
    ASSERT_TRUE(sidecar.ok()) << sidecar.status().message();
    ASSERT_EQ(head->landmarks.points.size(), 68u);
    EXPECT_EQ((landmark_positions(head->neutral, head->landmarks) - landmark_positions(head->neutral, *sidecar)).cwiseAbs().maxCoeff(),
              0.0f);
    const CliRun again = run("--source " + ict() + " --target " + (dir / "kept.glb").string() +
                             " --target-meshes head --no-find-landmarks --shapes mouthSmile_L -o " + (dir / "again.glb").string());
    ASSERT_EQ(again.code, 0) << again.output;
  }
  // Its head moves as the face alone does (the same transfer, the same vertices).
  const CliRun alone = run(common + " --no-keep-scene -o " + (dir / "alone.glb").string());
  ASSERT_EQ(alone.code, 0) << alone.output;
  EXPECT_EQ(alone.output.find("kept the scene"), std::string::npos) << alone.output;
  auto a = io::read_gltf(dir / "kept.glb", {"head"}), b = io::read_gltf(dir / "alone.glb");
  ASSERT_TRUE(a.ok() && b.ok());
  tinygltf::Model m2;
  ASSERT_TRUE(io::load_gltf_model(dir / "alone.glb", m2).ok());
  EXPECT_TRUE(m2.skins.empty());
  EXPECT_EQ(m2.meshes.size(), 1u);
  ASSERT_EQ(a->deltas.size(), b->deltas.size());
  for (size_t k = 0; k < a->deltas.size(); ++k) EXPECT_EQ((a->deltas[k] - b->deltas[k]).cwiseAbs().maxCoeff(), 0.0f);
  // A performance is the kept file's animation of the head's weights, beside its own.
  const CliRun perf = run("--source " + ict() + " --target " + character.string() + " --target-meshes head --target-landmarks " +
                          (testing::source_dir() / "tests/data/landmarks/lee-perry-smith.landmarks.json").string() +
                          " --frames " + (testing::source_dir() / "tests/transfer/data/performance.csv").string() +
                          " -o " + (dir / "perf.glb").string());
  ASSERT_EQ(perf.code, 0) << perf.output;
  tinygltf::Model mp;
  ASSERT_TRUE(io::load_gltf_model(dir / "perf.glb", mp).ok());
  ASSERT_EQ(mp.animations.size(), 2u);
  EXPECT_EQ(mp.animations[1].channels.at(0).target_path, "weights");
  EXPECT_EQ(mp.nodes[size_t(mp.animations[1].channels.at(0).target_node)].mesh, 0);
  auto frames = transfer::read_gltf_weights(dir / "perf.glb");
  ASSERT_TRUE(frames.ok()) << frames.status().message();
  EXPECT_EQ(frames->times.size(), 6u);
  // A texture for a head without materials: the kept scene's head takes it as its material (the
  // image as the file holds it), the body stays without one.
  const std::string colour_map = data_path("lee-perry-smith/Map-COL.jpg").string();
  const CliRun tex = run(common + " --keep-scene --texture " + colour_map + " -o " + (dir / "tex.glb").string());
  ASSERT_EQ(tex.code, 0) << tex.output;
  EXPECT_NE(tex.output.find("kept the scene of " + character.string()), std::string::npos) << tex.output;
  {
    tinygltf::Model mt;
    ASSERT_TRUE(io::load_gltf_model(dir / "tex.glb", mt).ok());
    EXPECT_EQ(mt.skins.size(), 1u);
    ASSERT_EQ(mt.meshes.size(), 2u);
    const int mat = mt.meshes[0].primitives[0].material;
    ASSERT_GE(mat, 0);
    EXPECT_EQ(mt.meshes[1].primitives[0].material, -1);
    const int tex_index = mt.materials[size_t(mat)].pbrMetallicRoughness.baseColorTexture.index;
    ASSERT_GE(tex_index, 0);
    const tinygltf::Image& img = mt.images[size_t(mt.textures[size_t(tex_index)].source)];
    EXPECT_EQ(img.mimeType, "image/jpeg");
    auto bytes = io::read_texture_image(colour_map);
    ASSERT_TRUE(bytes.ok());
    const tinygltf::BufferView& view = mt.bufferViews[size_t(img.bufferView)];
    EXPECT_EQ(std::string(mt.buffers[0].data.begin() + std::ptrdiff_t(view.byteOffset),
                          mt.buffers[0].data.begin() + std::ptrdiff_t(view.byteOffset + view.byteLength)),
              bytes->bytes);
    auto back = io::read_gltf(dir / "tex.glb", {"head"});
    ASSERT_TRUE(back.ok()) << back.status().message();
    ASSERT_EQ(back->neutral.materials.size(), 1u);
    EXPECT_EQ(back->neutral.materials[0].base_color_texture.image, 0);
  }
  const CliRun obj = run("--source " + ict() + " --target " + ict_neutral() + " --shapes jawOpen --keep-scene -o " +
                         (dir / "obj.glb").string());
  EXPECT_NE(obj.code, 0) << obj.output;
  EXPECT_NE(obj.output.find("is not a glTF file"), std::string::npos) << obj.output;
  EXPECT_FALSE(fs::exists(dir / "obj.glb"));
  // With --no-keep-scene, the face alone with the texture.
  const CliRun tex_alone = run(common + " --no-keep-scene --texture " + colour_map + " -o " + (dir / "tex_alone.glb").string());
  ASSERT_EQ(tex_alone.code, 0) << tex_alone.output;
  tinygltf::Model ma;
  ASSERT_TRUE(io::load_gltf_model(dir / "tex_alone.glb", ma).ok());
  EXPECT_EQ(ma.meshes.size(), 1u);
  EXPECT_EQ(ma.images.size(), 1u);
}

TEST(TransferCli, ACutMouthGoesIntoAKeptSceneWithItsSkin) {
  // The far person's welded mouth on a skinned character (its head read alone): the cut's copies
  // join the head with their skin weights, and the head moves as the face alone does. Also with
  // UVs that part down the middle of the face (a seam through the mouth: the file then carries
  // facexfer's seam map, and glTF copies of the cut's vertices on both sides).
  const fs::path dir = testing::temp_dir("keep-scene-cut");
  auto person = testing::far_person(5000, false);
  ASSERT_TRUE(person.ok()) << person.status().message();
  for (bool seamed : {false, true}) {
    SCOPED_TRACE(seamed ? "with a UV seam through the mouth" : "without UVs");
    Rig face = person->rig;
    if (seamed) {
      const Eigen::Index nf = face.neutral.num_faces();
      face.neutral.UV.resize(3 * nf, 2);
      face.neutral.FUV.resize(nf, 3);
      for (Eigen::Index t = 0; t < nf; ++t) {
        const float side = (face.neutral.V.row(face.neutral.F(t, 0)) + face.neutral.V.row(face.neutral.F(t, 1)) +
                            face.neutral.V.row(face.neutral.F(t, 2)))(0) > 0 ? 0.5f : 0.0f;
        for (int c = 0; c < 3; ++c) {
          const Eigen::RowVector3f p = face.neutral.V.row(face.neutral.F(t, c));
          face.neutral.UV.row(3 * t + c) = Eigen::RowVector2f(0.01f * p(0) + side, 0.5f + 0.01f * p(1));
          face.neutral.FUV(t, c) = static_cast<int32_t>(3 * t + c);
        }
      }
    }
    const std::string tag = seamed ? "seamed" : "plain";
    const fs::path character = dir / (tag + ".glb"), sidecar = dir / (tag + ".landmarks.json");
    ASSERT_EQ(testing::write_skinned_character(face, character), "");
    ASSERT_TRUE(io::write_landmarks_json(face.landmarks, sidecar).ok());
    const std::string common = "--source " + ict() + " --target " + character.string() +
                               " --target-meshes head --target-landmarks " + sidecar.string() +
                               " --shapes jawOpen,mouthClose --cut-mouth";
    const CliRun kept = run(common + " -o " + (dir / (tag + "_kept.glb")).string());
    ASSERT_EQ(kept.code, 0) << kept.output;
    EXPECT_NE(kept.output.find("cut the mouth open along the inner lips"), std::string::npos) << kept.output;
    EXPECT_NE(kept.output.find("kept the scene of " + character.string()), std::string::npos) << kept.output;
    const CliRun alone = run(common + " --no-keep-scene -o " + (dir / (tag + "_alone.glb")).string());
    ASSERT_EQ(alone.code, 0) << alone.output;
    // The head and the body read together (two meshes; the scene places the body first, so the
    // landmarks move past its 3 vertices and 1 triangle): the head takes the cut's copies as when
    // read alone, the body is left as it was.
    auto together = io::read_gltf(character, {"head", "body"});
    ASSERT_TRUE(together.ok()) << together.status().message();
    ASSERT_EQ(together->neutral.num_vertices(), face.neutral.num_vertices() + 3);
    ASSERT_EQ(together->neutral.V.bottomRows(face.neutral.num_vertices()), face.neutral.V);
    Landmarks shifted = face.landmarks;
    for (SurfacePoint& p : shifted.points) {
      if (p.vertex >= 0) p.vertex += 3;
      if (p.triangle >= 0) p.triangle += 1;
    }
    const fs::path both_sidecar = dir / (tag + "_both.landmarks.json");
    ASSERT_TRUE(io::write_landmarks_json(shifted, both_sidecar).ok());
    const CliRun both = run("--source " + ict() + " --target " + character.string() +
                            " --target-meshes head,body --target-landmarks " + both_sidecar.string() +
                            " --shapes jawOpen,mouthClose --cut-mouth -o " + (dir / (tag + "_both.glb")).string());
    ASSERT_EQ(both.code, 0) << both.output;
    EXPECT_NE(both.output.find("kept the scene of " + character.string() + ": 2 meshes"), std::string::npos) << both.output;
    tinygltf::Model in;
    ASSERT_TRUE(io::load_gltf_model(character, in).ok());
    EXPECT_EQ(in.meshes[0].primitives[0].attributes.count("_FACEXFER_VERTEX"), seamed ? 1u : 0u);
    auto k = io::read_gltf(dir / (tag + "_kept.glb"), {"head"}), a = io::read_gltf(dir / (tag + "_alone.glb"));
    ASSERT_TRUE(k.ok()) << k.status().message();
    ASSERT_TRUE(a.ok()) << a.status().message();
    const Eigen::Index nv = face.neutral.num_vertices(), n = a->neutral.num_vertices();
    ASSERT_GT(n, nv);  // the copies
    // The same vertices (the copies in the cut's order), triangles, UVs, morphs and landmarks.
    ASSERT_EQ(k->neutral.num_vertices(), n);
    EXPECT_EQ(k->neutral.V, a->neutral.V);
    EXPECT_EQ(k->neutral.F, a->neutral.F);
    ASSERT_EQ(k->neutral.has_uv(), seamed);
    if (seamed) {
      for (Eigen::Index t = 0; t < k->neutral.num_faces(); ++t) {
        for (int c = 0; c < 3; ++c) {
          ASSERT_EQ(k->neutral.UV.row(k->neutral.FUV(t, c)), a->neutral.UV.row(a->neutral.FUV(t, c))) << t << " " << c;
        }
      }
    }
    ASSERT_EQ(k->names, a->names);
    for (size_t s = 0; s < k->deltas.size(); ++s) EXPECT_EQ((k->deltas[s] - a->deltas[s]).cwiseAbs().maxCoeff(), 0.0f) << s;
    auto h2 = io::read_gltf(dir / (tag + "_both.glb"), {"head"});
    ASSERT_TRUE(h2.ok()) << h2.status().message();
    ASSERT_EQ(h2->neutral.num_vertices(), n);
    EXPECT_EQ(h2->neutral.V, k->neutral.V);
    EXPECT_EQ(h2->neutral.F, k->neutral.F);
    ASSERT_EQ(h2->names, k->names);
    // The mapping saw the body too, far below the face, so the head's motion is compared within
    // a tolerance.
    for (size_t s = 0; s < k->deltas.size(); ++s)
      EXPECT_LT((h2->deltas[s] - k->deltas[s]).cwiseAbs().maxCoeff(), 1e-4f * std::max(1.0f, k->deltas[s].cwiseAbs().maxCoeff())) << s;
    auto body_in = io::read_gltf(character, {"body"}), body_out = io::read_gltf(dir / (tag + "_both.glb"), {"body"});
    ASSERT_TRUE(body_in.ok() && body_out.ok());
    EXPECT_EQ(body_out->neutral.V, body_in->neutral.V);
    EXPECT_EQ(body_out->neutral.F, body_in->neutral.F);
    tinygltf::Model m2;
    ASSERT_TRUE(io::load_gltf_model(dir / (tag + "_both.glb"), m2).ok());
    ASSERT_EQ(m2.meshes.size(), 2u);
    EXPECT_EQ(m2.skins.size(), 1u);
    EXPECT_EQ((landmark_positions(k->neutral, k->landmarks) - landmark_positions(a->neutral, a->landmarks)).cwiseAbs().maxCoeff(),
              0.0f);
    // The file: skin and body kept, every head attribute with an entry per glTF vertex, the
    // copies skinned as the vertices they copy.
    tinygltf::Model m;
    ASSERT_TRUE(io::load_gltf_model(dir / (tag + "_kept.glb"), m).ok());
    EXPECT_EQ(m.skins.size(), 1u);
    ASSERT_EQ(m.meshes.size(), 2u);
    const tinygltf::Primitive& head = m.meshes[0].primitives[0];
    const size_t ng = m.accessors[size_t(head.attributes.at("POSITION"))].count;
    EXPECT_GE(ng, size_t(n));
    for (const auto& [name, acc] : head.attributes) EXPECT_EQ(m.accessors[size_t(acc)].count, ng) << name;
    std::vector<double> weights, idx;
    ASSERT_TRUE(io::read_gltf_accessor(m, head.attributes.at("WEIGHTS_0"), 4, weights, "weights").ok());
    for (size_t g = 0; g < ng; ++g) EXPECT_EQ(weights[4 * g], 1.0) << g;
    ASSERT_TRUE(io::read_gltf_accessor(m, head.indices, 1, idx, "indices").ok());
    EXPECT_EQ(idx.size(), size_t(3 * face.neutral.num_faces()));
    EXPECT_EQ(*std::max_element(idx.begin(), idx.end()), double(ng - 1));
  }
}

TEST(TransferCli, KeepsTheTargetsOwnMorphTargetsFirstUnlessDropped) {
  // The skinned character's head has a morph target of its own, "smirk", with an animation of its
  // weight (tests/common/skinned_character.h).
  const fs::path dir = testing::temp_dir("own-morphs");
  auto face = io::load_rig(data_path("lee-perry-smith/LeePerrySmith.obj"));
  ASSERT_TRUE(face.ok()) << face.status().message();
  const fs::path character = dir / "character.glb";
  ASSERT_EQ(testing::write_skinned_character(*face, character, false, /*own_morph=*/true), "");
  auto own = io::read_gltf(character, {"head"});
  ASSERT_TRUE(own.ok()) << own.status().message();
  ASSERT_EQ(own->names, std::vector<std::string>{"smirk"});
  const std::string common = onto_character_head(character, "jawOpen,eyeBlink_L");
  // The kept scene: smirk first, as it was, its animation kept; then the transferred shapes.
  const CliRun kept = run(common + " -o " + (dir / "kept.glb").string());
  ASSERT_EQ(kept.code, 0) << kept.output;
  EXPECT_NE(kept.output.find("kept the target's own morph targets (1), before the 2 new ones"), std::string::npos)
      << kept.output;
  EXPECT_NE(kept.output.find("1 animation channel of its own morph weights kept"), std::string::npos) << kept.output;
  auto k = io::read_gltf(dir / "kept.glb", {"head"});
  ASSERT_TRUE(k.ok()) << k.status().message();
  ASSERT_EQ(k->names, (std::vector<std::string>{"smirk", "jawOpen", "eyeBlink_L"}));
  EXPECT_EQ((k->deltas[0] - own->deltas[0]).cwiseAbs().maxCoeff(), 0.0f);
  tinygltf::Model m;
  ASSERT_TRUE(io::load_gltf_model(dir / "kept.glb", m).ok());
  ASSERT_EQ(m.animations.size(), 2u);
  EXPECT_EQ(m.animations[1].name, "smirk");
  // The face alone keeps it too, and the transferred shapes are those of the kept scene.
  const CliRun alone = run(common + " --no-keep-scene -o " + (dir / "alone.glb").string());
  ASSERT_EQ(alone.code, 0) << alone.output;
  auto a = io::read_gltf(dir / "alone.glb");
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_EQ(a->names, k->names);
  for (size_t s = 0; s < 3; ++s) EXPECT_EQ((a->deltas[s] - k->deltas[s]).cwiseAbs().maxCoeff(), 0.0f) << s;
  // Onto the file written: its transferred shapes are replaced by name, smirk stays.
  const CliRun again = run("--source " + ict() + " --target " + (dir / "alone.glb").string() +
                           " --shapes jawOpen --smooth -o " + (dir / "again.glb").string());
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_NE(again.output.find("replaced by the transferred shape of that name or spelling: jawOpen"), std::string::npos)
      << again.output;
  auto g = io::read_gltf(dir / "again.glb");
  ASSERT_TRUE(g.ok()) << g.status().message();
  ASSERT_EQ(g->names, a->names);
  EXPECT_EQ((g->deltas[0] - own->deltas[0]).cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_GT((g->deltas[1] - a->deltas[1]).cwiseAbs().maxCoeff(), 0.0f);   // jawOpen smoothed now
  EXPECT_EQ((g->deltas[2] - a->deltas[2]).cwiseAbs().maxCoeff(), 0.0f);   // eyeBlink_L as it was
  // With --cut-mouth (the far person's welded mouth, with a shape of its own) the copies move as
  // the vertices they copy.
  auto person = testing::far_person(5000, false);
  ASSERT_TRUE(person.ok()) << person.status().message();
  Rig shaped = person->rig;
  shaped.names = {"smirk"};
  shaped.deltas = {MatrixX3f::Zero(shaped.neutral.num_vertices(), 3)};
  for (Eigen::Index v = 0; v < shaped.neutral.num_vertices(); v += 7) shaped.deltas[0].row(v) = Eigen::RowVector3f(0.1f, -0.2f, 0.05f);
  ASSERT_TRUE(io::save_rig(shaped, dir / "person.glb").ok());
  const CliRun cut = run("--source " + ict() + " --target " + (dir / "person.glb").string() + " --shapes jawOpen --cut-mouth -o " +
                         (dir / "cut.glb").string());
  ASSERT_EQ(cut.code, 0) << cut.output;
  EXPECT_NE(cut.output.find("cut the mouth open along the inner lips"), std::string::npos) << cut.output;
  auto c = io::read_gltf(dir / "cut.glb");
  ASSERT_TRUE(c.ok()) << c.status().message();
  ASSERT_EQ(c->names, (std::vector<std::string>{"smirk", "jawOpen"}));
  const Eigen::Index nv = shaped.neutral.num_vertices();
  ASSERT_GT(c->neutral.num_vertices(), nv);
  EXPECT_EQ((c->deltas[0].topRows(nv) - shaped.deltas[0]).cwiseAbs().maxCoeff(), 0.0f);
  int moved_copies = 0;
  for (Eigen::Index v = nv; v < c->neutral.num_vertices(); ++v) {
    Eigen::Index at = -1;  // the copy's original: the vertex at its place
    for (Eigen::Index u = 0; u < nv && at < 0; ++u)
      if (c->neutral.V.row(u) == c->neutral.V.row(v)) at = u;
    ASSERT_GE(at, 0) << v;
    EXPECT_EQ(c->deltas[0].row(v), shaped.deltas[0].row(at)) << v;
    moved_copies += c->deltas[0].row(v).squaredNorm() > 0;
  }
  EXPECT_GT(moved_copies, 0);
  // --drop-target-morphs: the transferred shapes alone, the smirk's animation dropped.
  const CliRun dropped = run(common + " --drop-target-morphs -o " + (dir / "dropped.glb").string());
  ASSERT_EQ(dropped.code, 0) << dropped.output;
  EXPECT_EQ(dropped.output.find("kept the target's own"), std::string::npos) << dropped.output;
  EXPECT_NE(dropped.output.find("1 animation channel of the old morph weights dropped"), std::string::npos)
      << dropped.output;
  auto d = io::read_gltf(dir / "dropped.glb", {"head"});
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d->names, (std::vector<std::string>{"jawOpen", "eyeBlink_L"}));
}

TEST(TransferCli, SaysWhereLidsWereBroughtInFrontOfTheEyesAndNoLidsInFrontLeavesThem) {
  // The Jeeliz fox's blink takes its lid behind its eye cap as carried (eye_parts.h).
  const fs::path dir = testing::temp_dir("lids-in-front");
  const std::string fox = testing::data_path("jeeliz-fox").string();
  const std::string sidecar = (testing::source_dir() / "tests/data/landmarks/jeeliz-fox.landmarks.json").string();
  auto report = [](const fs::path& p) {
    std::ifstream in(p);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  const CliRun in_front = run("--source " + ict() + " --target " + fox + " --target-landmarks " + sidecar +
                              " --shapes eyeBlink_R --report " + (dir / "a.json").string() + " -o " +
                              (dir / "a.glb").string());
  ASSERT_EQ(in_front.code, 0) << in_front.output;
  EXPECT_NE(in_front.output.find("[transfer] lids in front of the eyes: "), std::string::npos) << in_front.output;
  EXPECT_NE(report(dir / "a.json").find("\"lids_behind_eyes\""), std::string::npos);
  EXPECT_EQ(report(dir / "a.json").find("behind the eyeball"), std::string::npos);
  const CliRun behind = run("--source " + ict() + " --target " + fox + " --target-landmarks " + sidecar +
                            " --shapes eyeBlink_R --no-lids-in-front --report " + (dir / "b.json").string() +
                            " -o " + (dir / "b.glb").string());
  ASSERT_EQ(behind.code, 0) << behind.output;
  EXPECT_EQ(behind.output.find("lids in front of the eyes"), std::string::npos) << behind.output;
  const std::string b_report = report(dir / "b.json");
  const size_t warning = b_report.find("right eye: the lid passes ");
  ASSERT_NE(warning, std::string::npos) << b_report;
  EXPECT_NE(b_report.find(" eye widths behind the eyeball", warning), std::string::npos) << b_report;
}

TEST(TransferCli, UnknownShapeIsNamed) {
  const fs::path out = testing::temp_dir("unknown-shape") / "out.glb";
  const CliRun r = run("--source " + ict() + " --target " + ict_neutral() + " --shapes jawOpen,smirkOfDoom -o " +
                    out.string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("smirkOfDoom"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
  // Named before the target is read: a target without landmarks (whose finding would take
  // seconds, here refused) is not reached.
  const CliRun early = run("--source " + ict() + " --target " + data_path("lee-perry-smith").string() +
                           " --no-find-landmarks --shapes smirkOfDoom -o " + out.string());
  EXPECT_EQ(early.code, 1) << early.output;
  EXPECT_NE(early.output.find("--shapes: the source rig has no shape 'smirkOfDoom'"), std::string::npos) << early.output;
  EXPECT_EQ(early.output.find("loading target"), std::string::npos) << early.output;
  EXPECT_FALSE(fs::exists(out));
  // ARKit's spellings name the rig's shapes.
  const CliRun arkit = run("--source " + ict() + " --target " + ict_neutral() + " --shapes eyeBlinkLeft,cheekPuff -o " +
                           out.string());
  ASSERT_EQ(arkit.code, 0) << arkit.output;
  auto written = io::read_gltf(out);
  ASSERT_TRUE(written.ok()) << written.status().message();
  EXPECT_EQ(written->names, (std::vector<std::string>{"eyeBlink_L", "cheekPuff_L", "cheekPuff_R"}));
}

TEST(TransferCli, AnOutputThatCannotBeWrittenFailsBeforeTheWork) {
  const fs::path dir = testing::temp_dir("unwritable");
  // -o into a folder that is not there: said before the inputs are read.
  const CliRun r = run("--source " + ict() + " --target " + ict_neutral() + " --shapes jawOpen -o " +
                       (dir / "nowhere" / "out.glb").string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("-o: " + (dir / "nowhere" / "out.glb").string() + ": cannot write there"), std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("loading source"), std::string::npos) << r.output;
  // A report that cannot be written: no GLB written first.
  const CliRun rep = run("--source " + ict() + " --target " + ict_neutral() + " --shapes jawOpen --report " +
                         (dir / "nowhere" / "r.json").string() + " -o " + (dir / "out.glb").string());
  EXPECT_EQ(rep.code, 1) << rep.output;
  EXPECT_NE(rep.output.find("--report: "), std::string::npos) << rep.output;
  EXPECT_FALSE(fs::exists(dir / "out.glb"));
}

TEST(TransferCli, MapWeldsASourceInPiecesAsTransferDoes) {
  // ICT FaceKit with three shapes, written one piece per triangle: `map` reads its shapes to weld
  // the copies they move alike, so `transfer --mapping` gives what `transfer` alone gives.
  const fs::path dir = testing::temp_dir("map-source-pieces");
  const Rig& ict = testing::shared_rig("ict-facekit");
  std::vector<std::string> keep = {"jawOpen", "mouthSmile_R", "eyeBlink_L"};
  Rig three;
  three.neutral = ict.neutral;
  three.landmarks = ict.landmarks;
  for (const std::string& n : keep) {
    three.names.push_back(n);
    three.deltas.push_back(ict.deltas[size_t(std::find(ict.names.begin(), ict.names.end(), n) - ict.names.begin())]);
  }
  std::vector<int32_t> original;
  const Rig split = testing::split_per_triangle(three, original);
  const fs::path source = dir / "split.glb";
  ASSERT_TRUE(io::save_rig(split, source).ok());
  const std::string lps = data_path("lee-perry-smith").string() + " --target-landmarks " +
                          (testing::source_dir() / "tests/data/landmarks/lee-perry-smith.landmarks.json").string();
  const CliRun alone = run("--source " + source.string() + " --target " + lps + " -o " + (dir / "alone.glb").string());
  ASSERT_EQ(alone.code, 0) << alone.output;
  EXPECT_NE(alone.output.find("source seams: " + std::to_string(split.neutral.num_vertices() - ict.neutral.num_vertices() +
                                                               transfer::source_seams(three).copies())),
            std::string::npos)
      << alone.output;
  const CliRun map = run_command("map " + source.string() + " " + lps + " -o " + (dir / "m.fxmap").string());
  ASSERT_EQ(map.code, 0) << map.output;
  EXPECT_NE(map.output.find("source seam copies welded"), std::string::npos) << map.output;
  // The report counts the file's vertices first, the welded ones beside the copies.
  EXPECT_NE(map.output.find("source: " + std::to_string(split.neutral.num_vertices()) + " vertices"), std::string::npos)
      << map.output;
  const CliRun reused = run("--source " + source.string() + " --target " + lps + " --mapping " + (dir / "m.fxmap").string() +
                            " -o " + (dir / "reused.glb").string());
  ASSERT_EQ(reused.code, 0) << reused.output;
  auto a = io::read_gltf(dir / "alone.glb"), b = io::read_gltf(dir / "reused.glb");
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->names, keep);
  ASSERT_EQ(b->names, keep);
  for (size_t k = 0; k < keep.size(); ++k) EXPECT_EQ((a->deltas[k] - b->deltas[k]).cwiseAbs().maxCoeff(), 0.0f) << keep[k];
}

TEST(TransferCli, MappingOfAnotherMeshIsRefused) {
  auto mp = io::read_obj(data_path("mediapipe/canonical_face_model.obj"));
  ASSERT_TRUE(mp.ok()) << mp.status().message();
  const fs::path map = write_copy_mapping(*mp, {}, "mediapipe");
  const fs::path out = testing::temp_dir("wrong-mapping") / "out.glb";
  const CliRun r = run("--source " + ict() + " --target " + ict_neutral() + " --mapping " + map.string() + " -o " +
                    out.string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("--mapping " + map.string()), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("468"), std::string::npos) << r.output;  // the mapping's vertex count
  EXPECT_FALSE(fs::exists(out));
}

TEST(TransferCli, BadFramesFileNamesTheColumn) {
  const fs::path dir = testing::temp_dir("bad-frames");
  // mouthOpen: no ICT FaceKit shape and no ARKit one (those the rig lacks are left out with a note).
  std::ofstream(dir / "perf.csv") << "time,jawOpen,mouthOpen\n0,0.5,1\n";
  const CliRun r = run("--source " + ict() + " --target " + ict_neutral() + " --shapes jawOpen --frames " +
                    (dir / "perf.csv").string() + " -o " + (dir / "out.glb").string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("'mouthOpen'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("perf.csv"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out.glb"));
}

// A given mapping, the CPU reference, mesh frames of the source's topology: the GLB, the report
// and the OBJ sequence, each frame the source frame's displacement carried over.
TEST(TransferCli, MeshFramesBecomeAnObjSequenceAndAnAnimatedGlb) {
  const Rig& ict_rig = testing::shared_rig("ict-facekit");
  const fs::path dir = testing::temp_dir("frames");
  const fs::path map = write_copy_mapping(ict_rig.neutral, ict_rig.landmarks, "ict");
  const auto jaw = std::find(ict_rig.names.begin(), ict_rig.names.end(), "jawOpen") - ict_rig.names.begin();
  const auto blink = std::find(ict_rig.names.begin(), ict_rig.names.end(), "eyeBlink_L") - ict_rig.names.begin();
  fs::create_directories(dir / "frames");
  Mesh f = ict_rig.neutral;
  f.V = ict_rig.neutral.V + 0.5f * ict_rig.deltas[jaw];
  ASSERT_TRUE(io::write_obj(f, dir / "frames" / "a.obj").ok());
  f.V = ict_rig.neutral.V + ict_rig.deltas[blink] + 0.25f * ict_rig.deltas[jaw];
  ASSERT_TRUE(io::write_obj(f, dir / "frames" / "b.obj").ok());
  const CliRun r = run("--cpu --source " + ict() + " --target " + ict_neutral() + " --mapping " + map.string() +
                    " --shapes jawOpen,eyeBlink_L --frames " + (dir / "frames").string() + " --sequence-obj " +
                    (dir / "seq").string() + " --report " + (dir / "q.json").string() + " -o " +
                    (dir / "out.glb").string());
  ASSERT_EQ(r.code, 0) << r.output;
  std::cerr << r.output;
  auto back = io::read_gltf(dir / "out.glb");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->names, (std::vector<std::string>{"jawOpen", "eyeBlink_L"}));
  EXPECT_TRUE(fs::exists(dir / "q.json"));
  EXPECT_NE(r.output.find("mapping 0.0 (given)"), std::string::npos) << r.output;
  for (int k = 0; k < 2; ++k) {
    const fs::path frame = dir / "seq" / (k == 0 ? "frame_00000.obj" : "frame_00001.obj");
    auto V = io::read_obj_positions(frame);
    ASSERT_TRUE(V.ok()) << V.status().message();
    const MatrixX3f want = k == 0 ? MatrixX3f(0.5f * ict_rig.deltas[jaw])
                                  : MatrixX3f(ict_rig.deltas[blink] + 0.25f * ict_rig.deltas[jaw]);
    const MatrixX3f got = *V - ict_rig.neutral.V;
    const double e_disp = 100 * (got - want).rowwise().norm().sum() / want.rowwise().norm().sum();
    std::cerr << frame.filename() << ": e_disp against the source frame " << e_disp << " %\n";
    EXPECT_LT(e_disp, 3.5);
  }
  EXPECT_FALSE(fs::exists(dir / "seq" / "frame_00002.obj"));
}

// A glTF animation of morph weights as the source performance (named the ARKit way, as an
// ARKit capture exported from Blender would be): the target's GLB carries the same weights on
// the rig's shape names at the same times, and a shape the rig lacks is an error naming it.
TEST(TransferCli, GltfAnimationFramesBecomeTheTargetsAnimation) {
  const Rig& ict_rig = testing::shared_rig("ict-facekit");
  const fs::path dir = testing::temp_dir("gltf-frames");
  const fs::path map = write_copy_mapping(ict_rig.neutral, ict_rig.landmarks, "ict-gltf");
  // Any mesh with the morph targets named: only the animation and the names are read.
  Rig perf = testing::tiny_rig({"eyeBlinkLeft", "jawOpen"});
  Eigen::MatrixXf w(3, 2);
  w << 0, 0, 1, 0.5f, 0.25f, 1;
  ASSERT_TRUE(transfer::write_gltf_animation(perf, {0, 0.4f, 0.8f}, w, dir / "perf.glb").ok());
  const CliRun r = run("--cpu --source " + ict() + " --target " + ict_neutral() + " --mapping " + map.string() +
                       " --shapes jawOpen,eyeBlink_L --frames " + (dir / "perf.glb").string() + " -o " +
                       (dir / "out.glb").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("3 keys of 2 weights from perf.glb"), std::string::npos) << r.output;
  auto back = transfer::read_gltf_weights(dir / "out.glb");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->names, (std::vector<std::string>{"jawOpen", "eyeBlink_L"}));
  EXPECT_EQ(back->times, (std::vector<float>{0, 0.4f, 0.8f}));
  ASSERT_EQ(back->weights.rows(), 3);
  EXPECT_EQ(back->weights.col(0), w.col(1));  // jawOpen
  EXPECT_EQ(back->weights.col(1), w.col(0));  // eyeBlink_L

  // An ARKit shape ICT FaceKit lacks is left out, and the output says so.
  perf.names = {"eyeBlinkLeft", "tongueOut"};
  ASSERT_TRUE(transfer::write_gltf_animation(perf, {0, 0.4f, 0.8f}, w, dir / "tongue.glb").ok());
  const CliRun t = run("--cpu --source " + ict() + " --target " + ict_neutral() + " --mapping " + map.string() +
                       " --shapes jawOpen,eyeBlink_L --frames " + (dir / "tongue.glb").string() + " -o " +
                       (dir / "tongue_out.glb").string());
  EXPECT_EQ(t.code, 0) << t.output;
  EXPECT_NE(t.output.find("left out ARKit shapes that no transferred shape matches: tongueOut (largest weight 1)"),
            std::string::npos)
      << t.output;
  // A name that is no ARKit shape and matches nothing is an error naming it and the file.
  perf.names = {"eyeBlinkLeft", "jawOpn"};
  ASSERT_TRUE(transfer::write_gltf_animation(perf, {0, 0.4f, 0.8f}, w, dir / "typo.glb").ok());
  const CliRun e = run("--cpu --source " + ict() + " --target " + ict_neutral() + " --mapping " + map.string() +
                       " --shapes jawOpen,eyeBlink_L --frames " + (dir / "typo.glb").string() + " -o " +
                       (dir / "typo_out.glb").string());
  EXPECT_EQ(e.code, 1) << e.output;
  EXPECT_NE(e.output.find("'jawOpn'"), std::string::npos) << e.output;
  EXPECT_NE(e.output.find("typo.glb"), std::string::npos) << e.output;
  EXPECT_FALSE(fs::exists(dir / "typo_out.glb"));
}

// --arkit-names: the GLB's morph targets take ARKit's names, browInnerUp is added as the sum of
// ICT FaceKit's halves, a shape ARKit lacks keeps its name; convert does the same.
TEST(TransferCli, ArkitNamesNameTheMorphTargetsAsArkitDoes) {
  const Rig& ict_rig = testing::shared_rig("ict-facekit");
  const fs::path dir = testing::temp_dir("arkit-names");
  const fs::path map = write_copy_mapping(ict_rig.neutral, ict_rig.landmarks, "ict-arkit");
  const CliRun r = run("--cpu --source " + ict() + " --target " + ict_neutral() + " --mapping " + map.string() +
                       " --shapes eyeBlink_L,browInnerUp_L,browInnerUp_R,cheekRaiser_L --arkit-names -o " +
                       (dir / "out.glb").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("ARKit names: 2 of ARKit's 52 shapes; added as the sum of their halves: browInnerUp = "
                          "browInnerUp_L + browInnerUp_R"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("kept under their own names: cheekRaiser_L"), std::string::npos) << r.output;
  auto back = io::load_rig(dir / "out.glb");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->names,
            (std::vector<std::string>{"eyeBlinkLeft", "browInnerUp_L", "browInnerUp_R", "cheekRaiser_L", "browInnerUp"}));
  ASSERT_EQ(back->num_shapes(), 5u);
  EXPECT_GT(back->deltas[1].norm(), 0.0f);
  EXPECT_TRUE(back->deltas[4].isApprox(back->deltas[1] + back->deltas[2], 1e-6f));

  const CliRun c = run_command("convert " + ict() + " -o " + (dir / "ict.glb").string() + " --arkit-names");
  ASSERT_EQ(c.code, 0) << c.output;
  EXPECT_NE(c.output.find("51 of ARKit's 52 shapes"), std::string::npos) << c.output;
  auto converted = io::load_rig(dir / "ict.glb");
  ASSERT_TRUE(converted.ok()) << converted.status().message();
  EXPECT_EQ(converted->num_shapes(), 59u);
  EXPECT_NE(std::find(converted->names.begin(), converted->names.end(), "mouthSmileLeft"), converted->names.end());
}

// The default device: a GPU when there is one; on a machine whose only Vulkan device is a CPU
// driver (lavapipe, as in CI) the CPU reference, and --device still runs the kernels on it.
TEST(TransferCli, DefaultDeviceIsAGpuElseTheCpuReference) {
  auto instance = vk::Instance::create();
  ASSERT_TRUE(instance.ok()) << instance.status().message();
  auto chosen = vk::choose_device(instance->devices(), "");
  ASSERT_TRUE(chosen.ok()) << chosen.status().message();
  const vk::PhysicalDeviceInfo& d = instance->devices()[chosen->index];
  const Rig& ict_rig = testing::shared_rig("ict-facekit");
  const fs::path map = write_copy_mapping(ict_rig.neutral, ict_rig.landmarks, "ict-device");
  const fs::path dir = testing::temp_dir("default-device");
  const std::string common = "--source " + ict() + " --target " + ict_neutral() + " --mapping " + map.string() +
                             " --shapes jawOpen -o " + (dir / "out.glb").string();
  const CliRun by_default = run(common);
  ASSERT_EQ(by_default.code, 0) << by_default.output;
  if (d.type == VK_PHYSICAL_DEVICE_TYPE_CPU) {
    EXPECT_NE(by_default.output.find("[device] CPU reference (no GPU"), std::string::npos) << by_default.output;
    EXPECT_NE(by_default.output.find("on CPU reference"), std::string::npos) << by_default.output;
  } else {
    EXPECT_NE(by_default.output.find("[device] " + d.name), std::string::npos) << by_default.output;
  }
  const CliRun named = run(common + " --device " + std::to_string(d.index));
  ASSERT_EQ(named.code, 0) << named.output;
  EXPECT_NE(named.output.find("[device] " + d.name), std::string::npos) << named.output;
  EXPECT_EQ(named.output.find("CPU reference"), std::string::npos) << named.output;
}

}  // namespace
}  // namespace facexfer
