// ARKit names for a rig's shapes (host/transfer/arkit.h): ICT FaceKit's 57, and the rules on
// small rigs.
#include "host/transfer/arkit.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "host/io/rig.h"
#include "tests/transfer/assets.h"

namespace facexfer {
namespace {

using transfer::arkit_names;
using transfer::kArkitShapeNames;

// ICT FaceKit's names (its folder's file names, without reading the meshes) take 51 of ARKit's
// 52: all but tongueOut, which it has no shape for; browInnerUp and cheekPuff as the sums of its
// halves. Its four shapes ARKit lacks keep their names, and no name is given twice.
TEST(ArkitNames, IctFaceKitTakesAllButTongueOut) {
  auto folder = io::scan_rig_folder(testing::data_path("ict-facekit"));
  ASSERT_TRUE(folder.ok()) << folder.status().message();
  ASSERT_EQ(folder->names.size(), 57u);
  const transfer::ArkitNames plan = arkit_names(folder->names);
  EXPECT_EQ(plan.missing, std::vector<std::string>{"tongueOut"});
  ASSERT_EQ(plan.sums.size(), 2u);
  std::vector<std::string> all = plan.names;
  for (const auto& [name, halves] : plan.sums) {
    all.push_back(name);
    const std::string l = folder->names[halves[0]], r = folder->names[halves[1]];
    EXPECT_EQ(l, name + "_L");
    EXPECT_EQ(r, name + "_R");
  }
  EXPECT_EQ(plan.sums[0].first, "browInnerUp");
  EXPECT_EQ(plan.sums[1].first, "cheekPuff");
  EXPECT_EQ(std::set<std::string>(all.begin(), all.end()).size(), all.size());  // unique
  for (const std::string& a : kArkitShapeNames) {
    if (a == "tongueOut") continue;
    EXPECT_NE(std::find(all.begin(), all.end(), a), all.end()) << a;
  }
  std::vector<std::string> kept = plan.unmatched;
  std::sort(kept.begin(), kept.end());
  EXPECT_EQ(kept, (std::vector<std::string>{"PupilDilate_L", "PupilDilate_R", "cheekRaiser_L", "cheekRaiser_R"}));
  // Renamed: every name but the halves, the kept four and those ARKit spells the same (jawOpen ...).
  const auto same = std::count_if(folder->names.begin(), folder->names.end(), [](const std::string& n) {
    return std::find(kArkitShapeNames.begin(), kArkitShapeNames.end(), n) != kArkitShapeNames.end();
  });
  EXPECT_EQ(plan.renamed, 57u - 4u - 4u - size_t(same));
  EXPECT_EQ(plan.names[size_t(std::find(folder->names.begin(), folder->names.end(), "eyeBlink_L") - folder->names.begin())],
            "eyeBlinkLeft");
  const std::string line = transfer::describe(plan);
  EXPECT_NE(line.find("51 of ARKit's 52"), std::string::npos) << line;
  EXPECT_NE(line.find("missing: tongueOut"), std::string::npos) << line;
}

TEST(ArkitNames, SumsAreAppendedAndASecondMatchKeepsItsName) {
  Rig rig = testing::tiny_rig({"browInnerUp_R", "eyeBlink_L", "eyeBlinkLeft", "browInnerUp_L", "jawLeft"});
  const transfer::ArkitNames plan = arkit_names(rig.names);
  // eyeBlink_L takes the name; eyeBlinkLeft, matching a name already taken, keeps its own.
  EXPECT_EQ(plan.names, (std::vector<std::string>{"browInnerUp_R", "eyeBlinkLeft", "eyeBlinkLeft", "browInnerUp_L", "jawLeft"}));
  EXPECT_EQ(plan.unmatched, std::vector<std::string>{"eyeBlinkLeft"});
  ASSERT_EQ(plan.sums.size(), 1u);
  EXPECT_EQ(plan.sums[0].first, "browInnerUp");
  EXPECT_EQ(plan.sums[0].second, (std::array<size_t, 2>{3, 0}));  // left half, right half
  const Rig before = rig;
  transfer::apply_arkit_names(plan, rig);
  ASSERT_EQ(rig.num_shapes(), 6u);
  EXPECT_EQ(rig.names.back(), "browInnerUp");
  EXPECT_EQ(rig.deltas.back(), before.deltas[3] + before.deltas[0]);
  for (size_t k = 0; k < 5; ++k) EXPECT_EQ(rig.deltas[k], before.deltas[k]) << k;  // the rig's own untouched
  EXPECT_EQ(plan.names[1], "eyeBlinkLeft");
}

}  // namespace
}  // namespace facexfer
