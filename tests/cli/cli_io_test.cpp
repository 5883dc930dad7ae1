// The `info` and `convert` commands, run as a user runs them: the built facexfer binary, its exit
// code, stdout and stderr.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tests/common/test_data.h"

namespace facexfer {
namespace {

namespace fs = std::filesystem;

struct Outcome {
  int exit_code = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

// Runs `facexfer ARGS...` from the build folder with stdout and stderr captured in files.
Outcome run_facexfer(const std::vector<std::string>& args) {
  static int n = 0;
  const fs::path dir = testing::temp_dir("cli_run_" + std::to_string(n++));
  std::string cmd = quoted((testing::binary_dir() / "facexfer").string());
  for (const auto& a : args) cmd += " " + quoted(a);
  cmd += " >" + quoted((dir / "out").string()) + " 2>" + quoted((dir / "err").string());
  const int status = std::system(cmd.c_str());
  Outcome r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(dir / "out");
  r.err = slurp(dir / "err");
  return r;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

size_t files_in(const fs::path& dir) {
  return static_cast<size_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

TEST(cliInfo, DescribesTheIctFolder) {
  Outcome r = run_facexfer({"info", testing::data_path("ict-facekit").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "ICT FaceKit folder")) << r.out;
  EXPECT_TRUE(contains(r.out, "26,719")) << r.out;
  EXPECT_TRUE(contains(r.out, "25,836 quads")) << r.out;
  EXPECT_TRUE(contains(r.out, "yes, 68")) << r.out;
  EXPECT_TRUE(contains(r.out, "morph targets   57")) << r.out;
  EXPECT_TRUE(contains(r.out, "jawOpen")) << r.out;
}

TEST(cliInfo, JsonIsMachineReadable) {
  Outcome r = run_facexfer({"info", "--json", testing::data_path("lee-perry-smith/LeePerrySmith.obj").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json j = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << r.out;
  EXPECT_EQ(j["vertices"], 8838);
  EXPECT_EQ(j["polygons"]["count"], 8839);
  EXPECT_EQ(j["uv"], true);
  EXPECT_EQ(j["landmarks"]["present"], false);
  EXPECT_EQ(j["morph_targets"].size(), 0u);
  EXPECT_EQ(j["bounds"]["min"].size(), 3u);
  EXPECT_EQ(j["seam_copies"], 0);
  EXPECT_EQ(j["components_welded"], 1);
}

TEST(cliInfo, SaysHowManyVerticesAreSeamCopies) {
  // The Jeeliz boy: 655 pieces along its UV seams, 16 parts once its 2,108 copies are welded.
  Outcome r = run_facexfer({"info", testing::data_path("jeeliz-boy").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "components      655 (16 with its 2,108 seam copies welded")) << r.out;
  Outcome j = run_facexfer({"info", "--json", testing::data_path("jeeliz-boy").string()});
  ASSERT_EQ(j.exit_code, 0) << j.err;
  nlohmann::json doc = nlohmann::json::parse(j.out, nullptr, false);
  ASSERT_FALSE(doc.is_discarded()) << j.out;
  EXPECT_EQ(doc["seam_copies"], 2108);
  EXPECT_EQ(doc["components_welded"], 16);
}

// --meshes picks a glTF's meshes by name; a name it lacks, or --meshes on an OBJ, is an error
// naming the file (and the meshes it has).
TEST(cliInfo, MeshesOptionPicksAGltfsMeshesByName) {
  const fs::path dir = testing::temp_dir("cli_meshes");
  const fs::path glb = dir / "fox.glb";
  ASSERT_EQ(run_facexfer({"convert", testing::data_path("jeeliz-fox").string(), "-o", glb.string()}).exit_code, 0);
  Outcome all = run_facexfer({"info", glb.string(), "--json"});
  ASSERT_EQ(all.exit_code, 0) << all.err;
  Outcome bad = run_facexfer({"info", glb.string(), "--meshes", "head, eyes"});
  EXPECT_EQ(bad.exit_code, 1) << bad.err;
  EXPECT_TRUE(contains(bad.err, "fox.glb: no mesh named 'head'")) << bad.err;
  EXPECT_TRUE(contains(bad.err, "its meshes: ")) << bad.err;
  // The mesh's own name, as the error lists it, picks it.
  const std::string listed = bad.err.substr(bad.err.find("its meshes: ") + 12);
  const std::string first = listed.substr(0, listed.find_first_of(",)"));
  Outcome one = run_facexfer({"info", glb.string(), "--meshes", first, "--json"});
  ASSERT_EQ(one.exit_code, 0) << one.err;
  EXPECT_EQ(nlohmann::json::parse(one.out)["vertices"], nlohmann::json::parse(all.out)["vertices"]);
  Outcome obj = run_facexfer({"info", testing::data_path("lee-perry-smith/LeePerrySmith.obj").string(), "--meshes", "x"});
  EXPECT_EQ(obj.exit_code, 1);
  EXPECT_TRUE(contains(obj.err, "LeePerrySmith.obj: meshes can be chosen by name in a .glb or .gltf only")) << obj.err;
  Outcome xfer = run_facexfer({"transfer", "--source", testing::data_path("ict-facekit").string(), "--target", glb.string(),
                               "--target-meshes", "head", "-o", (dir / "out.glb").string()});
  EXPECT_EQ(xfer.exit_code, 1) << xfer.err;
  EXPECT_TRUE(contains(xfer.err, "--target " + glb.string() + ": " + glb.string() + ": no mesh named 'head'")) << xfer.err;
  EXPECT_FALSE(fs::exists(dir / "out.glb"));
}

TEST(cliInfo, MissingFileFailsNamingIt) {
  Outcome r = run_facexfer({"info", "/nonexistent/face.obj"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, "/nonexistent/face.obj")) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST(cliInfo, HelpTeachesTheCommand) {
  Outcome r = run_facexfer({"info", "--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_TRUE(contains(r.out, "usage: facexfer info")) << r.out;
  EXPECT_TRUE(contains(r.out, "--json")) << r.out;
  Outcome none = run_facexfer({"info"});
  EXPECT_EQ(none.exit_code, 2) << "no FILE is a usage error";
}

// Fox folder -> GLB, then info on the GLB: the 11 Jeeliz morphs survive with their names.
TEST(cliConvert, JeelizFoxToGlbKeepsTheNamedMorphs) {
  const fs::path dir = testing::temp_dir("cli_convert_fox");
  Outcome r = run_facexfer({"convert", testing::data_path("jeeliz-fox").string(), "-o", (dir / "fox.glb").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "11 expressions")) << r.err;
  EXPECT_TRUE(contains(r.err, " s (read ")) << "a summary with timings: " << r.err;
  Outcome info = run_facexfer({"info", "--json", (dir / "fox.glb").string()});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  nlohmann::json j = nlohmann::json::parse(info.out);
  EXPECT_EQ(j["vertices"], 9157);
  ASSERT_EQ(j["morph_targets"].size(), 11u);
  EXPECT_EQ(j["morph_targets"][0]["name"], "smileRight");
  EXPECT_EQ(j["morph_targets"][10]["name"], "mouthNasty");
  EXPECT_EQ(files_in(dir), 1u) << "only fox.glb, no temporary file";
}

TEST(cliConvert, LandmarksOptionIsWrittenIntoTheGlb) {
  const fs::path dir = testing::temp_dir("cli_convert_landmarks");
  std::string a = "[";
  for (int i = 0; i < 68; ++i) a += std::to_string(i * 6) + (i < 67 ? "," : "]");
  std::ofstream(dir / "lm.json") << a;
  Outcome r = run_facexfer({"convert", testing::data_path("mediapipe/canonical_face_model.obj").string(), "-o",
                    (dir / "mp.glb").string(), "--landmarks", (dir / "lm.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  Outcome info = run_facexfer({"info", "--json", (dir / "mp.glb").string()});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_EQ(nlohmann::json::parse(info.out)["landmarks"]["count"], 68);
}

// A convert that fails leaves no output and no temporary file, exits 1, and says which file.
TEST(cliConvert, FailedConvertLeavesNoOutputNorTemporaryFile) {
  const fs::path dir = testing::temp_dir("cli_convert_fail");
  const fs::path in = dir / "rig";
  fs::create_directories(in);
  std::ofstream(in / "neutral.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  std::ofstream(in / "smile.obj") << "v 0 0 0\nv 1 0 0\n";  // one vertex short
  const fs::path out_dir = dir / "out";
  fs::create_directories(out_dir);
  Outcome r = run_facexfer({"convert", in.string(), "-o", (out_dir / "rig.glb").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, "smile.obj")) << r.err;
  EXPECT_TRUE(contains(r.err, "has 2 vertices")) << r.err;
  EXPECT_EQ(files_in(out_dir), 0u);

  // A truncated input file: the message names it and its line.
  std::ofstream(dir / "cut.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2";
  Outcome cut = run_facexfer({"convert", (dir / "cut.obj").string(), "-o", (out_dir / "cut.glb").string()});
  EXPECT_EQ(cut.exit_code, 1);
  EXPECT_TRUE(contains(cut.err, "cut.obj:4:")) << cut.err;
  EXPECT_EQ(files_in(out_dir), 0u);

  // An output folder that does not exist.
  Outcome nowhere = run_facexfer({"convert", (in / "neutral.obj").string(), "-o", (dir / "missing" / "x.glb").string()});
  EXPECT_EQ(nowhere.exit_code, 1);
  EXPECT_TRUE(contains(nowhere.err, "x.glb")) << nowhere.err;
  EXPECT_FALSE(fs::exists(dir / "missing"));

  // Bad landmarks.
  std::ofstream(dir / "bad.json") << "[1, 2, 3]";
  Outcome lm = run_facexfer({"convert", (in / "neutral.obj").string(), "-o", (out_dir / "n.glb").string(), "--landmarks",
                     (dir / "bad.json").string()});
  EXPECT_EQ(lm.exit_code, 1);
  EXPECT_TRUE(contains(lm.err, "bad.json")) << lm.err;
  EXPECT_EQ(files_in(out_dir), 0u);
}

TEST(cliConvert, UsageErrorsExitWithTwo) {
  const std::string in = testing::data_path("mediapipe/canonical_face_model.obj").string();
  Outcome no_out = run_facexfer({"convert", in});
  EXPECT_EQ(no_out.exit_code, 2);
  EXPECT_TRUE(contains(no_out.err, "-o")) << no_out.err;
  Outcome bad_ext = run_facexfer({"convert", in, "-o", "face.fbx"});
  EXPECT_EQ(bad_ext.exit_code, 2);
  EXPECT_TRUE(contains(bad_ext.err, "face.fbx")) << bad_ext.err;
  Outcome help = run_facexfer({"convert", "--help"});
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_TRUE(contains(help.out, "usage: facexfer convert IN -o OUT")) << help.out;
}

// OBJ output keeps the polygons and says that the expressions are dropped.
TEST(cliConvert, ToObjKeepsThePolygonsAndWarnsAboutShapes) {
  const fs::path dir = testing::temp_dir("cli_convert_obj");
  Outcome r = run_facexfer({"convert", testing::data_path("jeeliz-fox").string(), "-o", (dir / "fox.obj").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "not written")) << r.err;
  Outcome info = run_facexfer({"info", "--json", (dir / "fox.obj").string()});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_EQ(nlohmann::json::parse(info.out)["polygons"]["count"], 9028);
}

// The video stage is a module (host/sfm/module.h): the other commands start without OpenCV and
// dlib, whose ~240 libraries took ~0.2 s to load at every start. glibc's loader names every
// library it opens under LD_DEBUG=files.
TEST(cliStart, CommandsOutsideTheVideoStageLoadNeitherOpenCvNorDlib) {
  const fs::path dir = testing::temp_dir("cli_start_libs");
  const std::string cmd = "LD_DEBUG=files " + quoted((testing::binary_dir() / "facexfer").string()) + " info " +
                          quoted(testing::data_path("mediapipe/canonical_face_model.obj").string()) + " >" +
                          quoted((dir / "out").string()) + " 2>" + quoted((dir / "err").string());
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << slurp(dir / "err");
  const std::string loaded = slurp(dir / "err");
  ASSERT_TRUE(contains(loaded, "libvulkan")) << "LD_DEBUG=files printed no library list: " << loaded.substr(0, 500);
  EXPECT_FALSE(contains(loaded, "libopencv")) << loaded;
  EXPECT_FALSE(contains(loaded, "libdlib")) << loaded;
}

// Where the kernel gives transparent huge pages on request, facexfer re-executes itself once with
// glibc's huge-page tunable (host/core/process_memory.h): its libraries are loaded twice, then
// the command runs once. Not when turned off, nor when the tunable is set already.
TEST(cliStart, ReExecutesOnceForHugePagesUnlessTold) {
  std::ifstream thp("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string mode;
  if (!std::getline(thp, mode) || !contains(mode, "[madvise]"))
    GTEST_SKIP() << "transparent huge pages are not 'madvise' here (" << mode << "): no re-exec to test";
  const fs::path dir = testing::temp_dir("cli_start_thp");
  auto loads = [&](const std::string& env) {
    const std::string cmd = env + " LD_DEBUG=files " + quoted((testing::binary_dir() / "facexfer").string()) +
                            " --version >" + quoted((dir / "out").string()) + " 2>" + quoted((dir / "err").string());
    const int status = std::system(cmd.c_str());
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << env << ": " << slurp(dir / "err");
    const std::string out = slurp(dir / "out"), err = slurp(dir / "err");
    EXPECT_TRUE(contains(out, "facexfer")) << env << ": " << out;
    EXPECT_EQ(out.find("facexfer"), out.rfind("facexfer")) << env << ": the command ran twice: " << out;
    int n = 0;
    const std::string load = "file=libvulkan.so.1 [0];  generating link map";  // once per load
    for (size_t at = err.find(load); at != std::string::npos; at = err.find(load, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(loads("env -u GLIBC_TUNABLES -u FACEXFER_NO_HUGE_PAGES"), 2);
  EXPECT_EQ(loads("FACEXFER_NO_HUGE_PAGES=1"), 1);
  EXPECT_EQ(loads("GLIBC_TUNABLES=glibc.malloc.hugetlb=0"), 1);
}

TEST(cliStart, AMissingVideoStageModuleIsNamedAndNothingIsWritten) {
  const fs::path dir = testing::temp_dir("cli_start_module");
  const fs::path out = dir / "face.glb";
  const std::string cmd = "FACEXFER_SFM_MODULE=/no/such/libfacexfer_sfm.so " +
                          quoted((testing::binary_dir() / "facexfer").string()) + " reconstruct " +
                          quoted((dir / "clip.mp4").string()) + " -o " + quoted(out.string()) + " 2>" +
                          quoted((dir / "err").string());
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const std::string err = slurp(dir / "err");
  EXPECT_TRUE(contains(err, "the video stage module /no/such/libfacexfer_sfm.so is missing")) << err;
  EXPECT_FALSE(fs::exists(out));
}

// A bad option of the video stage is refused before its module is loaded: a usage error naming
// the option, even where the module is missing.
TEST(cliStart, ABadReconstructOptionIsRefusedBeforeTheModuleLoads) {
  const fs::path dir = testing::temp_dir("cli_start_option");
  const std::string cmd = "FACEXFER_SFM_MODULE=/no/such/libfacexfer_sfm.so " +
                          quoted((testing::binary_dir() / "facexfer").string()) + " reconstruct " +
                          quoted((dir / "clip.mp4").string()) + " -o " + quoted((dir / "face.glb").string()) +
                          " --stride 0 2>" + quoted((dir / "err").string());
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  const std::string err = slurp(dir / "err");
  EXPECT_TRUE(contains(err, "--stride must be >= 1")) << err;
  EXPECT_FALSE(contains(err, "module")) << err;
  EXPECT_FALSE(fs::exists(dir / "face.glb"));
}

// `map` as `transfer`: a face without landmarks gets them found (MediaPipe's face, which dlib
// finds on its render), or with --no-find-landmarks an error naming the file.
TEST(cliMap, FindsTheLandmarksOfAFaceWithoutThemOrSaysSo) {
  const fs::path dir = testing::temp_dir("cli_map_find");
  const std::string target = testing::data_path("mediapipe/canonical_face_model.obj").string();
  Outcome r = run_facexfer({"map", testing::data_path("ict-facekit").string(), target, "-o", (dir / "m.fxmap").string(),
                            "--no-find-landmarks"});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "--target " + target + ": no landmarks found")) << r.err;
  EXPECT_FALSE(fs::exists(dir / "m.fxmap"));
  r = run_facexfer({"map", testing::data_path("ict-facekit").string(), target, "-o", (dir / "m.fxmap").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.err, target + " has no landmarks: finding them")) << r.err;
  EXPECT_TRUE(contains(r.out, "(landmarks found by `facexfer landmarks`)")) << r.out;
  EXPECT_TRUE(fs::exists(dir / "m.fxmap"));
}


// --carry picks how target points reach the source (host/mapping/landmark_warp.h): the default
// inverse-consistent splines and the one-way spline both map, to different places; a value that
// is neither is a usage error naming the option and the value, with nothing written.
TEST(cliMap, CarryOptionPicksTheWarpOrNamesTheBadValue) {
  const fs::path dir = testing::temp_dir("cli_map_carry");
  const std::string source = testing::data_path("ict-facekit").string();
  const std::string target = testing::data_path("lee-perry-smith/LeePerrySmith.obj").string();
  const std::string lm = (testing::source_dir() / "tests/data/landmarks/lee-perry-smith.landmarks.json").string();
  std::string bytes[2];
  const char* carries[2] = {"thin-plate", "thin-plate-direct"};
  for (int k = 0; k < 2; ++k) {
    const fs::path out = dir / (std::string(carries[k]) + ".fxmap");
    Outcome r = run_facexfer({"map", source, target, "--target-landmarks", lm, "--carry", carries[k], "-o", out.string()});
    ASSERT_EQ(r.exit_code, 0) << carries[k] << ": " << r.err;
    bytes[k] = slurp(out);
    EXPECT_FALSE(bytes[k].empty()) << carries[k];
  }
  EXPECT_NE(bytes[0], bytes[1]) << "the two carries gave the same mapping";
  Outcome bad = run_facexfer({"map", source, target, "--target-landmarks", lm, "--carry", "bogus", "-o",
                              (dir / "bad.fxmap").string()});
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_TRUE(contains(bad.err, "--carry: 'bogus'")) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "bad.fxmap"));
  Outcome eval = run_facexfer({"evaluate", "--carry", "bogus"});
  EXPECT_EQ(eval.exit_code, 2) << eval.err;
  EXPECT_TRUE(contains(eval.err, "--carry: 'bogus'")) << eval.err;
}

// `map` reads a glTF/GLB target as `transfer` does (what `reconstruct` and `convert` write), with
// the landmarks the file carries: the same mapping as from the OBJ and its landmark sidecar. It
// used to read the GLB as an OBJ and fail on its bytes.
TEST(cliMap, ReadsAGlbTargetWithItsOwnLandmarks) {
  const fs::path dir = testing::temp_dir("cli_map_glb");
  const std::string source = testing::data_path("ict-facekit").string();
  const std::string obj = testing::data_path("lee-perry-smith/LeePerrySmith.obj").string();
  const std::string lm = (testing::source_dir() / "tests/data/landmarks/lee-perry-smith.landmarks.json").string();
  const fs::path glb = dir / "lee.glb";
  Outcome c = run_facexfer({"convert", obj, "-o", glb.string(), "--landmarks", lm});
  ASSERT_EQ(c.exit_code, 0) << c.err;
  Outcome a = run_facexfer({"map", source, obj, "--target-landmarks", lm, "-o", (dir / "obj.fxmap").string()});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  Outcome b = run_facexfer({"map", source, glb.string(), "-o", (dir / "glb.fxmap").string(), "--no-find-landmarks"});
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_TRUE(contains(b.out, "target: " + glb.string() + " (landmarks " + glb.string() + ")")) << b.out;
  EXPECT_EQ(slurp(dir / "obj.fxmap"), slurp(dir / "glb.fxmap"));
}

// evaluate --targets: an empty list is a usage error, a name that is no target a failure that
// lists the targets, and in both cases nothing is written.
TEST(cliEvaluate, TargetsOptionNamesAnUnknownTarget) {
  const fs::path dir = testing::temp_dir("cli_eval_targets");
  Outcome empty = run_facexfer({"evaluate", "--targets", ",", "--json", (dir / "a.json").string()});
  EXPECT_EQ(empty.exit_code, 2) << empty.err;
  EXPECT_TRUE(contains(empty.err, "--targets")) << empty.err;
  Outcome unknown = run_facexfer({"evaluate", "--protocol", "double", "--quick", "--cpu", "--data",
                                  testing::data_dir().string(), "--landmarks-dir",
                                  (testing::source_dir() / "tests/data/landmarks").string(), "--targets",
                                  "ict-facekit,nobody", "--json", (dir / "b.json").string()});
  EXPECT_EQ(unknown.exit_code, 1) << unknown.err;
  EXPECT_TRUE(contains(unknown.err, "no evaluation target 'nobody'")) << unknown.err;
  EXPECT_TRUE(contains(unknown.err, "ict-facekit")) << unknown.err;
  EXPECT_FALSE(fs::exists(dir / "a.json"));
  EXPECT_FALSE(fs::exists(dir / "b.json"));
}

}  // namespace
}  // namespace facexfer
