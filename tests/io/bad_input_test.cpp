// Bad input, one test each: every error is a Status whose message names the file and the
// problem (and, for OBJ, the line).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "host/io/gltf.h"
#include "host/io/obj.h"
#include "host/io/rig.h"
#include "tests/common/test_data.h"
#include "tests/io/io_test_util.h"

namespace facexfer {
namespace {

using testing::error_mentions;
using testing::write_text;

const char* kTriangle = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

Status read(const std::string& name, const std::string& text) {
  const auto path = write_text(testing::temp_dir("bad_" + name) / name, text);
  return io::read_obj(path).status();
}

// The file stops in the middle of a face line, without its newline.
TEST(ioBadInput, TruncatedObjFace) {
  EXPECT_TRUE(error_mentions(read("cut.obj", std::string(kTriangle) + "f 1 2"),
                             {"cut.obj:4:", "2 corner", "truncated"}));
  EXPECT_TRUE(error_mentions(read("cut2.obj", std::string(kTriangle) + "f 1/1/1 2/2/2 3/"),
                             {"cut2.obj:4:", "'3/'", "cut off", "truncated"}));
  EXPECT_TRUE(error_mentions(read("cut3.obj", "v 0 0 0\nv 1 0"), {"cut3.obj:2:", "2 coordinate", "truncated"}));
}

TEST(ioBadInput, MalformedObjNumber) {
  EXPECT_TRUE(error_mentions(read("num.obj", "v 0 0 0\nv 1 0x1 0\nv 0 1 0\nf 1 2 3\n"),
                             {"num.obj:2:", "malformed number '0x1'"}));
  EXPECT_TRUE(error_mentions(read("corner.obj", std::string(kTriangle) + "f 1 2 three\n"),
                             {"corner.obj:4:", "malformed face corner 'three'"}));
}

TEST(ioBadInput, ObjFaceIndexOutOfRange) {
  EXPECT_TRUE(error_mentions(read("range.obj", std::string(kTriangle) + "f 1 2 3\nf 1 2 9\n"),
                             {"range.obj:5:", "vertex index 9 is out of range", "3 vertices"}));
  EXPECT_TRUE(error_mentions(read("zero.obj", std::string(kTriangle) + "f 0 1 2\n"), {"zero.obj:4:", "index 0"}));
  EXPECT_TRUE(error_mentions(read("rel.obj", std::string(kTriangle) + "f -1 -2 -4\n"),
                             {"rel.obj:4:", "-4", "before the first vertex"}));
  EXPECT_TRUE(error_mentions(read("uv.obj", std::string(kTriangle) + "vt 0 0\nf 1/1 2/1 3/2\n"),
                             {"uv.obj:5:", "texture coordinate index 2 is out of range"}));
}

TEST(ioBadInput, ObjNanCoordinate) {
  EXPECT_TRUE(error_mentions(read("nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n"), {"nan.obj:2:", "NaN"}));
}

TEST(ioBadInput, ObjInfiniteCoordinate) {
  EXPECT_TRUE(error_mentions(read("inf.obj", "v 0 0 0\nv 1 0 -inf\nv 0 1 0\nf 1 2 3\n"), {"inf.obj:2:", "infinite"}));
  EXPECT_TRUE(error_mentions(read("big.obj", "v 0 0 0\nv 1 0 1e39\nv 0 1 0\nf 1 2 3\n"), {"big.obj:2:", "infinite"}));
}

TEST(ioBadInput, EmptyObj) {
  EXPECT_TRUE(error_mentions(read("empty.obj", "# nothing here\n"), {"empty.obj", "empty mesh"}));
  EXPECT_TRUE(error_mentions(read("none.obj", ""), {"none.obj", "empty mesh"}));
}

TEST(ioBadInput, MissingFile) {
  EXPECT_TRUE(error_mentions(io::read_obj("/nonexistent/face.obj").status(), {"/nonexistent/face.obj", "No such file"}));
  EXPECT_TRUE(error_mentions(io::read_gltf("/nonexistent/face.glb").status(), {"/nonexistent/face.glb", "No such file"}));
  EXPECT_TRUE(error_mentions(io::load_rig("/nonexistent/rig").status(), {"/nonexistent/rig", "no such file"}));
}

TEST(ioBadInput, ExpressionWithADifferentVertexCount) {
  const auto dir = testing::temp_dir("bad_rig_counts");
  write_text(dir / "neutral.obj", std::string(kTriangle) + "f 1 2 3\n");
  write_text(dir / "ok.obj", kTriangle);
  write_text(dir / "short.obj", "v 0 0 0\nv 1 0 0\n");
  const Status s = io::load_rig(dir).status();
  EXPECT_TRUE(error_mentions(s, {"short.obj", "has 2 vertices", "neutral.obj", "has 3"}));
}

TEST(ioBadInput, LandmarkIndexOutOfRange) {
  const auto dir = testing::temp_dir("bad_landmarks");
  write_text(dir / "face.obj", std::string(kTriangle) + "f 1 2 3\n");
  std::string a = "{\"landmarks\": [";
  for (int i = 0; i < kNumLandmarks; ++i) a += (i == 30 ? "7" : "1") + std::string(i + 1 < kNumLandmarks ? "," : "]}");
  write_text(dir / "face.landmarks.json", a);
  EXPECT_TRUE(error_mentions(io::load_rig(dir / "face.obj").status(),
                             {"face.landmarks.json", "landmark 30 (nose)", "vertex 7", "out of range"}));
  std::string t = "{\"landmarks\": [";
  for (int i = 0; i < kNumLandmarks; ++i)
    t += (i == 3 ? "{\"triangle\": 1, \"bary\": [1, 0, 0]}" : "0") + std::string(i + 1 < kNumLandmarks ? "," : "]}");
  write_text(dir / "tri.json", t);
  io::LoadRigOptions o;
  o.landmarks = dir / "tri.json";
  EXPECT_TRUE(error_mentions(io::load_rig(dir / "face.obj", o).status(), {"tri.json", "landmark 3 (jaw)", "triangle 1"}));
}

Rig tiny_rig() {
  Rig r;
  auto m = io::parse_obj(std::string(kTriangle) + "f 1 2 3\n", "t.obj");
  r.neutral = *m;
  r.names = {"a"};
  r.deltas = {MatrixX3f::Constant(3, 3, 0.5f)};
  return r;
}

TEST(ioBadInput, TruncatedGlb) {
  auto bytes = io::encode_gltf(tiny_rig(), true, "t.glb");
  ASSERT_TRUE(bytes.ok());
  const auto path = write_text(testing::temp_dir("bad_glb") / "cut.glb", bytes->substr(0, bytes->size() / 2));
  EXPECT_TRUE(error_mentions(io::read_gltf(path).status(), {"cut.glb", "not a valid GLB", "truncated"}));
  const auto head = write_text(testing::temp_dir("bad_glb_head") / "head.glb", bytes->substr(0, 10));
  EXPECT_TRUE(error_mentions(io::read_gltf(head).status(), {"head.glb", "not a valid GLB"}));
}

TEST(ioBadInput, MalformedGltfJson) {
  auto text = io::encode_gltf(tiny_rig(), false, "t.gltf");
  ASSERT_TRUE(text.ok());
  const auto path = write_text(testing::temp_dir("bad_gltf") / "broken.gltf", text->substr(0, text->size() - 20));
  EXPECT_TRUE(error_mentions(io::read_gltf(path).status(), {"broken.gltf", "not a valid glTF"}));
  const auto junk = write_text(testing::temp_dir("bad_gltf_junk") / "junk.gltf", "{\"asset\": {\"version\": \"2.0\"},, }");
  EXPECT_TRUE(error_mentions(io::read_gltf(junk).status(), {"junk.gltf", "not a valid glTF"}));
}

TEST(ioBadInput, GltfAccessorPastTheEndOfItsBuffer) {
  auto text = io::encode_gltf(tiny_rig(), false, "t.gltf");
  ASSERT_TRUE(text.ok());
  // A POSITION accessor that claims more vertices than its bufferView holds.
  nlohmann::json j = nlohmann::json::parse(*text);
  const int pos = j["meshes"][0]["primitives"][0]["attributes"]["POSITION"];
  j["accessors"][pos]["count"] = 300;
  EXPECT_TRUE(error_mentions(io::decode_gltf(j.dump(), "long.gltf", ".").status(), {"long.gltf", "POSITION", "past the end"}));
}

TEST(ioBadInput, AGltfThatRequiresAnExtensionWeDoNotReadIsRefusedByName) {
  auto text = io::encode_gltf(tiny_rig(), false, "t.gltf");
  ASSERT_TRUE(text.ok());
  for (const char* ext : {"KHR_draco_mesh_compression", "EXT_meshopt_compression", "EXT_made_up"}) {
    nlohmann::json j = nlohmann::json::parse(*text);
    j["extensionsUsed"] = {ext};
    j["extensionsRequired"] = {ext};
    const Status s = io::decode_gltf(j.dump(), "packed.gltf", ".").status();
    EXPECT_TRUE(error_mentions(s, {"packed.gltf", std::string("requires the glTF extension ") + ext})) << s.message();
    EXPECT_EQ(s.message().find("compressed") != std::string::npos, std::string(ext) != "EXT_made_up") << s.message();
  }
  // Required extensions it reads (integer attributes, texture transforms) or keeps (materials).
  for (const char* ext : {"KHR_mesh_quantization", "KHR_texture_transform", "KHR_materials_unlit"}) {
    nlohmann::json j = nlohmann::json::parse(*text);
    j["extensionsUsed"] = {ext};
    j["extensionsRequired"] = {ext};
    EXPECT_TRUE(io::decode_gltf(j.dump(), "fine.gltf", ".").ok()) << ext;
  }
  // Used but not required: read (a reader may ignore it).
  nlohmann::json j = nlohmann::json::parse(*text);
  j["extensionsUsed"] = {"EXT_made_up"};
  EXPECT_TRUE(io::decode_gltf(j.dump(), "optional.gltf", ".").ok());
}

TEST(ioBadInput, UnsupportedInputAndFolderWithoutNeutral) {
  const auto dir = testing::temp_dir("bad_inputs");
  EXPECT_TRUE(error_mentions(io::load_rig(write_text(dir / "face.fbx", "x")).status(), {"face.fbx", "unsupported input"}));
  const auto folder = dir / "rig";
  std::filesystem::create_directories(folder);
  EXPECT_TRUE(error_mentions(io::load_rig(folder).status(), {"rig", "no .obj files"}));
  write_text(folder / "a.obj", kTriangle);
  write_text(folder / "b.obj", kTriangle);
  EXPECT_TRUE(error_mentions(io::load_rig(folder).status(), {"rig", "neutral.obj, base.obj"}));
}

}  // namespace
}  // namespace facexfer
