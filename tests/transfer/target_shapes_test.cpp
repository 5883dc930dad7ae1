// transfer::with_target_shapes: the target's own blendshapes beside the transferred ones.
#include <gtest/gtest.h>

#include "host/transfer/target_shapes.h"

namespace facexfer {
namespace {

MatrixX3f field(float v, Eigen::Index rows = 4) { return MatrixX3f::Constant(rows, 3, v); }

TEST(TargetShapes, OwnShapesComeFirstInTheirOrderAndASharedNameTakesTheTransferredShape) {
  Rig transferred;
  transferred.neutral.V = MatrixX3f::Zero(4, 3);
  transferred.names = {"jawOpen", "eyeBlink_L", "smile"};
  transferred.deltas = {field(1), field(2), field(3)};
  transferred.landmarks.points.resize(68);
  transfer::TargetShapes info;
  auto r = transfer::with_target_shapes(transferred, {"visemeAA", "smile", "wink"}, {field(-1), field(-2), field(-3)}, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->names, (std::vector<std::string>{"visemeAA", "smile", "wink", "jawOpen", "eyeBlink_L"}));
  const std::vector<float> want = {-1, 3, -3, 1, 2};  // "smile" is the transfer's
  ASSERT_EQ(r->deltas.size(), want.size());
  for (size_t k = 0; k < want.size(); ++k) EXPECT_EQ(r->deltas[k], field(want[k])) << r->names[k];
  EXPECT_EQ(info.kept, 3u);
  EXPECT_EQ(info.replaced, std::vector<std::string>{"smile"});
  EXPECT_EQ(info.from_transfer, (std::vector<int>{-1, 2, -1, 0, 1}));
  EXPECT_EQ(r->landmarks.points.size(), 68u);
  EXPECT_EQ(r->neutral.V, transferred.neutral.V);
  // Another spelling of a transferred name (ARKit's, as a character's own shapes often have them)
  // takes that shape under its own name; a spelling two own shapes share is matched once.
  auto arkit = transfer::with_target_shapes(transferred, {"eyeBlinkLeft", "jawOpen", "JawOpen"},
                                            {field(-1), field(-2), field(-3)}, &info);
  ASSERT_TRUE(arkit.ok()) << arkit.status().message();
  EXPECT_EQ(arkit->names, (std::vector<std::string>{"eyeBlinkLeft", "jawOpen", "JawOpen", "smile"}));
  const std::vector<float> took = {2, 1, -3, 3};  // JawOpen: jawOpen is taken by its own name
  for (size_t k = 0; k < took.size(); ++k) EXPECT_EQ(arkit->deltas[k], field(took[k])) << arkit->names[k];
  EXPECT_EQ(info.replaced, (std::vector<std::string>{"eyeBlinkLeft (by eyeBlink_L)", "jawOpen"}));
  EXPECT_EQ(info.from_transfer, (std::vector<int>{1, 0, -1, 2}));
  // None of its own: the transferred rig as it is.
  auto none = transfer::with_target_shapes(transferred, {}, {}, &info);
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->names, transferred.names);
  EXPECT_EQ(info.kept, 0u);
  EXPECT_EQ(info.from_transfer, (std::vector<int>{0, 1, 2}));
}

TEST(TargetShapes, SizesThatDisagreeAreErrorsNamingTheShape) {
  Rig transferred;
  transferred.neutral.V = MatrixX3f::Zero(4, 3);
  transferred.names = {"jawOpen"};
  transferred.deltas = {field(1)};
  auto rows = transfer::with_target_shapes(transferred, {"wink"}, {field(1, 5)});
  ASSERT_FALSE(rows.ok());
  EXPECT_NE(rows.status().message().find("'wink' has 5 rows, the transferred rig 4 vertices"), std::string::npos)
      << rows.status().message();
  auto count = transfer::with_target_shapes(transferred, {"wink", "blink"}, {field(1)});
  ASSERT_FALSE(count.ok());
  EXPECT_NE(count.status().message().find("2 names for 1 shapes"), std::string::npos) << count.status().message();
}

}  // namespace
}  // namespace facexfer
