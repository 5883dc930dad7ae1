// Sequences: weight CSVs, ARKit-style name matching, least-squares weights of mesh frames, and
// the glTF animation of morph weights.
#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <cstdio>
#include <fstream>

#include "host/io/gltf.h"
#include "host/transfer/arkit.h"
#include "host/transfer/gltf_animation.h"
#include "host/transfer/sequence.h"
#include "tests/transfer/assets.h"

namespace facexfer {
namespace {

namespace fs = std::filesystem;
using transfer::shape_key;

fs::path write(const std::string& name, const std::string& text) {
  const fs::path p = testing::temp_dir("seq-" + name) / name;
  std::ofstream(p) << text;
  return p;
}

TEST(Sequence, ArkitNamesMatchIctNames) {
  EXPECT_EQ(shape_key("eyeBlinkLeft"), shape_key("eyeBlink_L"));
  EXPECT_EQ(shape_key("mouthSmileRight"), shape_key("mouthSmile_R"));
  EXPECT_EQ(shape_key("jawOpen"), shape_key("JawOpen"));
  EXPECT_NE(shape_key("eyeBlinkLeft"), shape_key("eyeBlink_R"));
  auto w = transfer::read_weights_csv(write("a.csv", "time,eyeBlinkLeft,jawOpen\n0,1,0.5\n0.04,0.5,0.25\n"));
  ASSERT_TRUE(w.ok()) << w.status().message();
  auto m = transfer::weights_for(*w, {"jawOpen", "eyeBlink_L", "eyeBlink_R"}, "a.csv");
  ASSERT_TRUE(m.ok()) << m.status().message();
  EXPECT_EQ(w->times, (std::vector<float>{0.0f, 0.04f}));
  Eigen::MatrixXf want(2, 3);
  want << 0.5f, 1, 0, 0.25f, 0.5f, 0;
  EXPECT_EQ(*m, want);
}

TEST(Sequence, CsvWithoutTimesUsesTheFrameRate) {
  auto w = transfer::read_weights_csv(write("b.csv", "jawOpen;mouthClose\n0;0\n1;0.5\n\n0.5;1\n"), 25.0);
  ASSERT_TRUE(w.ok()) << w.status().message();
  EXPECT_EQ(w->times, (std::vector<float>{0.0f, 0.04f, 0.08f}));
  EXPECT_FLOAT_EQ(w->weights(2, 1), 1.0f);
}

TEST(Sequence, BadCsvsNameTheFileAndLine) {
  auto a = transfer::read_weights_csv(write("c.csv", "time,jawOpen\n0,1\n0.1,abc\n"));
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.status().message().find("c.csv:3"), std::string::npos) << a.status().message();
  EXPECT_NE(a.status().message().find("abc"), std::string::npos);
  auto b = transfer::read_weights_csv(write("d.csv", "time,jawOpen\n0,1,2\n"));
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("d.csv:2"), std::string::npos) << b.status().message();
  auto c = transfer::read_weights_csv(write("e.csv", "time,jawOpen\n0.2,1\n0.1,1\n"));
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("increase"), std::string::npos) << c.status().message();
  auto d = transfer::read_weights_csv(write("f.csv", "time,jawOpen\n"));
  EXPECT_FALSE(d.ok());
}

// A take as Epic's Live Link Face app writes it (the usual recorder of ARKit captures): a
// Timecode column (time of day, HH:MM:SS:FF.fff at the take's rate), a BlendShapeCount column,
// ARKit's 52 shapes in PascalCase, then the head's and eyes' rotations.
std::string live_link_face_csv(int frames, int first_frame) {
  std::string csv =
      "Timecode,BlendShapeCount,EyeBlinkLeft,EyeLookDownLeft,EyeLookInLeft,EyeLookOutLeft,EyeLookUpLeft,"
      "EyeSquintLeft,EyeWideLeft,EyeBlinkRight,EyeLookDownRight,EyeLookInRight,EyeLookOutRight,EyeLookUpRight,"
      "EyeSquintRight,EyeWideRight,JawForward,JawRight,JawLeft,JawOpen,MouthClose,MouthFunnel,MouthPucker,"
      "MouthRight,MouthLeft,MouthSmileLeft,MouthSmileRight,MouthFrownLeft,MouthFrownRight,MouthDimpleLeft,"
      "MouthDimpleRight,MouthStretchLeft,MouthStretchRight,MouthRollLower,MouthRollUpper,MouthShrugLower,"
      "MouthShrugUpper,MouthPressLeft,MouthPressRight,MouthLowerDownLeft,MouthLowerDownRight,MouthUpperUpLeft,"
      "MouthUpperUpRight,BrowDownLeft,BrowDownRight,BrowInnerUp,BrowOuterUpLeft,BrowOuterUpRight,CheekPuff,"
      "CheekSquintLeft,CheekSquintRight,NoseSneerLeft,NoseSneerRight,TongueOut,HeadYaw,HeadPitch,HeadRoll,"
      "LeftEyeYaw,LeftEyePitch,LeftEyeRoll,RightEyeYaw,RightEyePitch,RightEyeRoll\n";
  for (int f = 0; f < frames; ++f) {
    const int n = first_frame + f;  // frames since 17:35:24:00 at 60 fps
    char tc[32];
    std::snprintf(tc, sizeof tc, "17:35:%02d:%02d.%03d", 24 + n / 60, n % 60, 0);
    csv += std::string(tc) + ",61";
    for (int c = 0; c < 52; ++c) {
      // EyeBlinkLeft (column 0) = f / 100, BrowInnerUp (43) = 0.5, TongueOut (51) = 0.01, others 0.
      const double v = c == 0 ? f / 100.0 : c == 43 ? 0.5 : c == 51 ? 0.01 : 0.0;
      csv += "," + std::to_string(v);
    }
    for (int c = 0; c < 9; ++c) csv += ",0.1";  // rotations (radians), not shape weights
    csv += "\n";
  }
  return csv;
}

TEST(Sequence, LiveLinkFaceCsvReadsAsItIs) {
  ASSERT_EQ(transfer::kArkitShapeNames.size(), 52u);
  // From 17:35:24:58: across a second boundary, so the rate is read off the frame numbers.
  const fs::path take = write("take.csv", live_link_face_csv(70, 58));
  auto w = transfer::read_weights_csv(take);
  ASSERT_TRUE(w.ok()) << w.status().message();
  ASSERT_EQ(w->names.size(), 52u);  // BlendShapeCount and the 9 rotations left out
  ASSERT_EQ(w->times.size(), 70u);
  for (size_t f = 0; f < w->times.size(); ++f) EXPECT_NEAR(w->times[f], f / 60.0, 1e-5) << f;  // from 0
  std::string notes;
  for (const auto& n : w->notes) notes += n + "\n";
  EXPECT_NE(notes.find("60 fps"), std::string::npos) << notes;
  EXPECT_NE(notes.find("10 columns"), std::string::npos) << notes;
  EXPECT_NE(notes.find("RightEyeRoll"), std::string::npos) << notes;

  // ICT FaceKit's names: BrowInnerUp drives both halves, TongueOut is left out with a note.
  const std::vector<std::string> ict = {"eyeBlink_L", "browInnerUp_L", "browInnerUp_R", "jawOpen"};
  std::vector<std::string> mapped;
  auto m = transfer::weights_for(*w, ict, "take.csv", &mapped);
  ASSERT_TRUE(m.ok()) << m.status().message();
  for (Eigen::Index f = 0; f < m->rows(); ++f) {
    EXPECT_FLOAT_EQ((*m)(f, 0), f / 100.0f);
    EXPECT_FLOAT_EQ((*m)(f, 1), 0.5f);
    EXPECT_FLOAT_EQ((*m)(f, 2), 0.5f);
    EXPECT_FLOAT_EQ((*m)(f, 3), 0.0f);
  }
  std::string m_notes;
  for (const auto& n : mapped) m_notes += n + "\n";
  EXPECT_NE(m_notes.find("BrowInnerUp -> browInnerUp_L + browInnerUp_R"), std::string::npos) << m_notes;
  EXPECT_NE(m_notes.find("TongueOut (largest weight 0.01)"), std::string::npos) << m_notes;

  // --fps overrides the rate read off the timecodes; one whose second cannot hold them is an error.
  auto at120 = transfer::read_weights_csv(take, 120.0);
  ASSERT_TRUE(at120.ok()) << at120.status().message();
  EXPECT_NEAR(at120->times[1], 1 / 120.0, 1e-5);
  EXPECT_NEAR(at120->times[2], 1.0 - 58 / 120.0, 1e-5);  // 17:35:25:00 after 17:35:24:58
  auto at30 = transfer::read_weights_csv(take, 30.0);
  ASSERT_FALSE(at30.ok());
  EXPECT_NE(at30.status().message().find("up to 59"), std::string::npos) << at30.status().message();
  // A take under a second says its rate is a guess.
  auto short_take = transfer::read_weights_csv(write("short.csv", live_link_face_csv(5, 0)));
  ASSERT_TRUE(short_take.ok()) << short_take.status().message();
  EXPECT_NE(short_take->notes[0].find("guess"), std::string::npos) << short_take->notes[0];

  // A malformed timecode names the file and line; a name that is no ARKit shape is still an error.
  auto bad = transfer::read_weights_csv(write("bad_tc.csv", "Timecode,JawOpen\n17:35:24:00.000,0\n17:35:24,1\n"));
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("bad_tc.csv:3"), std::string::npos) << bad.status().message();
  EXPECT_NE(bad.status().message().find("timecode"), std::string::npos) << bad.status().message();
  auto typo = transfer::read_weights_csv(write("typo.csv", "time,jawOpn\n0,1\n"));
  ASSERT_TRUE(typo.ok()) << typo.status().message();
  auto e = transfer::weights_for(*typo, ict, "typo.csv");
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.status().message().find("'jawOpn'"), std::string::npos) << e.status().message();
}

TEST(Sequence, LeastSquaresRecoversTheWeightsOfMeshFrames) {
  const Rig& ict = testing::shared_rig("ict-facekit");
  std::vector<MatrixX3f> deltas(ict.deltas.begin(), ict.deltas.begin() + 20);
  Eigen::MatrixXf truth(3, 20);
  truth.setRandom();
  std::vector<MatrixX3f> frames;
  for (int f = 0; f < 3; ++f) {
    MatrixX3f V = ict.neutral.V;
    for (int k = 0; k < 20; ++k) V += truth(f, k) * deltas[k];
    frames.push_back(V);
  }
  std::vector<double> residual;
  const Eigen::MatrixXf w = transfer::solve_frame_weights(ict.neutral.V, deltas, frames, &residual);
  const double err = (w - truth).cwiseAbs().maxCoeff();
  std::cerr << "20 ICT shapes, 3 frames: max weight error " << err << ", RMS fit " << residual[0] << "\n";
  EXPECT_LT(err, 1e-2);
  EXPECT_LT(residual[0], 1e-3);
}

TEST(Sequence, AnimationIsWrittenAsMorphWeightsOfTheMeshNode) {
  const Rig rig = testing::tiny_rig({"a", "b"});
  Eigen::MatrixXf w(3, 2);
  w << 0, 0, 1, 0.5f, 0, 1;
  const fs::path p = testing::temp_dir("anim") / "anim.glb";
  ASSERT_TRUE(transfer::write_gltf_animation(rig, {0, 0.5f, 1}, w, p).ok());
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, p.string())) << err;
  ASSERT_EQ(model.animations.size(), 1u);
  const auto& ch = model.animations[0].channels[0];
  EXPECT_EQ(ch.target_path, "weights");
  EXPECT_EQ(model.nodes[ch.target_node].mesh, 0);
  const auto& out = model.accessors[model.animations[0].samplers[0].output];
  EXPECT_EQ(out.count, 6u);
  const auto& view = model.bufferViews[out.bufferView];
  const float* data = reinterpret_cast<const float*>(model.buffers[view.buffer].data.data() + view.byteOffset);
  EXPECT_EQ(std::vector<float>(data, data + 6), (std::vector<float>{0, 0, 1, 0.5f, 0, 1}));

  const fs::path bad = testing::temp_dir("anim-bad") / "bad.glb";
  EXPECT_FALSE(transfer::write_gltf_animation(rig, {0, 1}, w, bad).ok()) << "3 rows of weights, 2 times";
  EXPECT_FALSE(transfer::write_gltf_animation(rig, {0, 0, 1}, w, bad).ok()) << "times not increasing";
  EXPECT_FALSE(fs::exists(bad));
}

// Replaces the animation sampler's output of the model at `path` by `bytes` (a new buffer view
// and accessor of `count` elements of `component`), sets its interpolation, writes it to `out`.
void rewrite_output(const fs::path& path, const fs::path& out, const std::string& interpolation, int component,
                    bool normalized, const void* bytes, size_t size, size_t count) {
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, path.string())) << err;
  tinygltf::Accessor a;
  a.bufferView = io::append_gltf_buffer_view(model, bytes, size);
  a.componentType = component;
  a.normalized = normalized;
  a.type = TINYGLTF_TYPE_SCALAR;
  a.count = count;
  model.accessors.push_back(a);
  model.animations[0].samplers[0].output = int(model.accessors.size()) - 1;
  model.animations[0].samplers[0].interpolation = interpolation;
  ASSERT_TRUE(loader.WriteGltfSceneToFile(&model, out.string(), true, true, true, out.extension() == ".glb"));
}

// An animation of morph weights reads back as its weights (the --frames input): as written, as
// a cubic spline (values between their tangents), as normalised bytes; and the files it cannot
// take are errors naming them.
TEST(Sequence, AnimationOfMorphWeightsReadsBackAsItsWeights) {
  const Rig rig = testing::tiny_rig({"jawOpen", "eyeBlinkLeft"});
  Eigen::MatrixXf w(3, 2);
  w << 0, 0, 1, 0.5f, 0.25f, 1;
  const fs::path dir = testing::temp_dir("anim-read");
  for (const char* name : {"perf.glb", "perf.gltf"}) {
    ASSERT_TRUE(transfer::write_gltf_animation(rig, {0, 0.5f, 1.25f}, w, dir / name).ok());
    auto back = transfer::read_gltf_weights(dir / name);
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_EQ(back->names, rig.names);
    EXPECT_EQ(back->times, (std::vector<float>{0, 0.5f, 1.25f}));
    EXPECT_EQ(back->weights, w) << name;
  }
  {  // Cubic spline: per key in-tangents, values, out-tangents.
    std::vector<float> cubic;
    for (int k = 0; k < 3; ++k)
      for (int part = 0; part < 3; ++part)
        for (int t = 0; t < 2; ++t) cubic.push_back(part == 1 ? w(k, t) : 9.0f + part);
    rewrite_output(dir / "perf.glb", dir / "cubic.glb", "CUBICSPLINE", TINYGLTF_COMPONENT_TYPE_FLOAT, false,
                   cubic.data(), cubic.size() * 4, cubic.size());
    auto back = transfer::read_gltf_weights(dir / "cubic.glb");
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_EQ(back->weights, w);
  }
  {  // Normalised unsigned bytes.
    const uint8_t bytes[6] = {0, 0, 255, 51, 0, 255};
    rewrite_output(dir / "perf.glb", dir / "bytes.glb", "STEP", TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, true, bytes, 6, 6);
    auto back = transfer::read_gltf_weights(dir / "bytes.glb");
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_FLOAT_EQ(back->weights(1, 1), 0.2f);
    EXPECT_FLOAT_EQ(back->weights(2, 1), 1.0f);
  }
  {  // Too few weights for the keys.
    const float few[4] = {0, 0, 1, 1};
    rewrite_output(dir / "perf.glb", dir / "few.glb", "LINEAR", TINYGLTF_COMPONENT_TYPE_FLOAT, false, few, 16, 4);
    auto back = transfer::read_gltf_weights(dir / "few.glb");
    ASSERT_FALSE(back.ok());
    EXPECT_NE(back.status().message().find("few.glb"), std::string::npos) << back.status().message();
    EXPECT_NE(back.status().message().find("4 weights for 3 keys of 2 targets"), std::string::npos)
        << back.status().message();
  }
  {  // No target names: the weights match nothing.
    tinygltf::Model model;
    tinygltf::TinyGLTF loader;
    std::string err, warn;
    ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, (dir / "perf.glb").string())) << err;
    model.meshes[0].extras = tinygltf::Value();
    for (auto& prim : model.meshes[0].primitives) prim.extras = tinygltf::Value();
    ASSERT_TRUE(loader.WriteGltfSceneToFile(&model, (dir / "nameless.glb").string(), true, true, true, true));
    auto back = transfer::read_gltf_weights(dir / "nameless.glb");
    ASSERT_FALSE(back.ok());
    EXPECT_NE(back.status().message().find("names no morph targets"), std::string::npos) << back.status().message();
  }
  {  // No animation: a rig written without one.
    ASSERT_TRUE(io::write_gltf(rig, dir / "still.glb").ok());
    auto back = transfer::read_gltf_weights(dir / "still.glb");
    ASSERT_FALSE(back.ok());
    EXPECT_NE(back.status().message().find("still.glb: no animation of morph weights"), std::string::npos)
        << back.status().message();
  }
  {  // Not glTF at all.
    std::ofstream(dir / "junk.glb") << "not a glb";
    auto back = transfer::read_gltf_weights(dir / "junk.glb");
    ASSERT_FALSE(back.ok());
    EXPECT_NE(back.status().message().find("junk.glb: not a valid glTF file"), std::string::npos)
        << back.status().message();
  }
}

}  // namespace
}  // namespace facexfer
