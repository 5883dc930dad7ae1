// Sequences: weight CSVs, ARKit-style name matching, least-squares weights of mesh frames, and
// the glTF animation of morph weights.
#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <fstream>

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
  Rig rig;
  rig.neutral.V.resize(3, 3);
  rig.neutral.V << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  rig.neutral.F.resize(1, 3);
  rig.neutral.F << 0, 1, 2;
  rig.neutral.face_polygon = {0};
  rig.neutral.polygon_sizes = {3};
  rig.names = {"a", "b"};
  rig.deltas = {MatrixX3f::Zero(3, 3), MatrixX3f::Zero(3, 3)};
  rig.deltas[0](0, 2) = 1;
  rig.deltas[1](1, 2) = 1;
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

}  // namespace
}  // namespace facexfer
