// The lid fit (host/transfer/lid_fit.h): ICT FaceKit's blinks onto shared meshes whose eyes open
// differently from ICT's. With the fit the lid gaps after a blink come within 0.5 mm of the
// source's closed gap at every lid pair; the fit is added to what the transfer kernel carries, so the GPU path
// gives what the CPU reference gives; a face onto itself is left alone.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>

#include "host/io/rig.h"
#include "host/transfer/lid_fit.h"
#include "host/transfer/quality.h"
#include "host/transfer/transfer_rig.h"
#include "tests/common/test_data.h"
#include "tests/transfer/far_person.h"
#include "tests/common/vk_fixture.h"
#include "tests/transfer/assets.h"

namespace facexfer {
namespace {

using testing::shared_rig;

class LidFitTest : public testing::VulkanTest {};


// |gap - expected| per lid pair for the two blinks (the pairs each one closes), in target units,
// in the order of the result's shapes; other shapes are skipped.
std::vector<double> lid_misses(const transfer::TransferResult& r) {
  std::vector<double> miss;
  for (const transfer::ShapeQuality& q : r.quality) {
    if (q.name != "eyeBlink_L" && q.name != "eyeBlink_R") continue;
    const bool left = q.name == "eyeBlink_L";
    for (int pi : left ? std::vector<int>{2, 3} : std::vector<int>{0, 1})
      miss.push_back(std::abs(q.gaps[size_t(pi)].gap - q.gaps[size_t(pi)].expected_gap));
  }
  return miss;
}

// ICT FaceKit with its eyes held at `weight` of its shapes `left` and `right` (its landmarks as
// they are): a face whose eyes open wider or narrower than the source's, all else the source.
Rig ict_with_eyes_held(const Rig& ict, const std::string& left, const std::string& right, float weight) {
  auto index = [&](const std::string& name) {
    const auto it = std::find(ict.names.begin(), ict.names.end(), name);
    EXPECT_NE(it, ict.names.end()) << name;
    return size_t(it - ict.names.begin());
  };
  Rig held;
  held.neutral = ict.neutral;
  held.neutral.V += weight * (ict.deltas[index(left)] + ict.deltas[index(right)]);
  held.landmarks = ict.landmarks;
  return held;
}

// The two blinks (the first two shapes): every lid pair off the source's closed gap by more than
// 0.5 mm when carried, within 0.5 mm with the fit (ICT FaceKit is in cm).
void expect_blinks_closed_by_the_fit(const transfer::TransferResult& plain, const transfer::TransferResult& fitted) {
  const std::vector<double> before = lid_misses(plain), after = lid_misses(fitted);
  ASSERT_EQ(before.size(), 4u);
  ASSERT_EQ(after.size(), 4u);
  for (size_t k = 0; k < 4; ++k) {
    std::printf("blink lid pair %zu: off the closed gap by %.2f mm carried, %.2f mm fitted (factor %.3f)\n", k,
                10 * before[k], 10 * after[k], fitted.lid_fit.ratio[k]);
    EXPECT_GT(before[k], 0.05);
    EXPECT_LE(after[k], 0.05);
  }
}

// The largest change the fit makes to each of `shapes` from `first` on (cm), printed.
std::map<std::string, double> changes_by_the_fit(const std::vector<std::string>& shapes, size_t first,
                                                 const transfer::TransferResult& plain,
                                                 const transfer::TransferResult& fitted) {
  std::map<std::string, double> change;
  for (size_t s = first; s < shapes.size(); ++s) {
    change[shapes[s]] = (fitted.rig.deltas[s] - plain.rig.deltas[s]).rowwise().norm().maxCoeff();
    std::printf("%s: largest change by the fit %.3g cm\n", shapes[s].c_str(), change[shapes[s]]);
  }
  return change;
}

TEST_F(LidFitTest, BlinksCloseNearerTheSourcesGap) {
  const Rig& ict = shared_rig("ict-facekit");
  const std::vector<std::pair<std::string, std::string>> targets = {
      {"lee-perry-smith/LeePerrySmith.obj", "lee-perry-smith.landmarks.json"},
      {"jeeliz-boy", "jeeliz-boy.landmarks.json"}};
  for (const auto& [path, sidecar] : targets) {
    const Rig target = testing::rig_with_sidecar(path, sidecar);
    ASSERT_FALSE(target.landmarks.empty()) << path;
    transfer::TransferOptions o;
    o.shapes = {"eyeBlink_L", "eyeBlink_R"};
    o.fit_lids = false;
    auto plain = transfer::transfer_rig(ict, target, o, nullptr);
    ASSERT_TRUE(plain.ok()) << plain.status().message();
    EXPECT_TRUE(plain->lid_fit.empty());  // o.fit_lids is false
    o.fit_lids = true;
    auto fitted = transfer::transfer_rig(ict, target, o, nullptr, &plain->mapping);
    ASSERT_TRUE(fitted.ok()) << fitted.status().message();
    ASSERT_FALSE(fitted->lid_fit.empty()) << path;
    const std::vector<double> before = lid_misses(*plain), after = lid_misses(*fitted);
    ASSERT_EQ(before.size(), 4u);
    ASSERT_EQ(after.size(), 4u);
    const double eye = (landmark_position(target.neutral, target.landmarks.points[45]) -
                        landmark_position(target.neutral, target.landmarks.points[36]))
                           .norm();
    double sum_before = 0, sum_after = 0;
    for (size_t k = 0; k < 4; ++k) {
      // In mm, taking the outer eye corners as 89 mm apart (the landmark model's mean face).
      std::printf("%s lid pair %zu: off the source's closed gap by %.2f mm without the fit, %.2f mm with it "
                  "(factor %.3f)\n",
                  path.c_str(), k, 100 * before[k] / eye * 0.89, 100 * after[k] / eye * 0.89,
                  fitted->lid_fit.ratio[k]);
      EXPECT_LE(after[k], before[k] + 1e-6) << path << " pair " << k;
      EXPECT_LE(89 * after[k] / eye, 0.5) << path << " pair " << k;  // the 0.5 mm
      sum_before += before[k];
      sum_after += after[k];
    }
    EXPECT_LT(sum_after, 0.8 * sum_before) << path;
    // The report knows the fit: a fitted lid's gap travels the target's own range, so a closed
    // lid on a narrower eye (the boy's 3.3 mm) is not reported as changing less than the source's.
    for (const transfer::ShapeQuality& q : fitted->quality)
      for (const std::string& w : q.warnings) EXPECT_EQ(w.find(" lid "), std::string::npos) << path << " " << q.name << ": " << w;
    // Shapes that do not touch the eyes are not changed by the fit.
    transfer::TransferOptions jaw;
    jaw.shapes = {"jawOpen"};
    jaw.quality = false;
    jaw.fit_lids = false;
    auto jaw_plain = transfer::transfer_rig(ict, target, jaw, nullptr, &plain->mapping);
    jaw.fit_lids = true;
    auto jaw_fitted = transfer::transfer_rig(ict, target, jaw, nullptr, &plain->mapping);
    ASSERT_TRUE(jaw_plain.ok() && jaw_fitted.ok());
    const double jaw_change = (jaw_fitted->rig.deltas[0] - jaw_plain->rig.deltas[0]).rowwise().norm().maxCoeff();
    const double jaw_max = jaw_plain->rig.deltas[0].rowwise().norm().maxCoeff();
    std::printf("%s jawOpen: largest change by the fit %.3g of its largest displacement\n", path.c_str(),
                jaw_change / jaw_max);
    EXPECT_LT(jaw_change, 0.02 * jaw_max) << path;
  }
}

TEST_F(LidFitTest, GpuMatchesCpuWithTheFit) {
  const Rig& ict = shared_rig("ict-facekit");
  const Rig target = testing::rig_with_sidecar("lee-perry-smith/LeePerrySmith.obj", "lee-perry-smith.landmarks.json");
  transfer::TransferOptions o;
  o.shapes = {"eyeBlink_L", "eyeBlink_R", "eyeSquint_L", "eyeWide_R"};
  o.fit_lids = true;
  o.quality = false;
  auto cpu = transfer::transfer_rig(ict, target, o, nullptr);
  ASSERT_TRUE(cpu.ok()) << cpu.status().message();
  auto gpu = transfer::transfer_rig(ict, target, o, &device(), &cpu->mapping);
  ASSERT_TRUE(gpu.ok()) << gpu.status().message();
  ASSERT_FALSE(cpu->lid_fit.vertex.empty());  // Lee Perry-Smith's eyes are narrower: the scale runs
  ASSERT_EQ(cpu->lid_fit.vertex, gpu->lid_fit.vertex);
  double worst = 0, scale = 0;
  for (size_t s = 0; s < cpu->rig.deltas.size(); ++s) {
    worst = std::max<double>(worst, (gpu->rig.deltas[s] - cpu->rig.deltas[s]).cwiseAbs().maxCoeff());
    scale = std::max<double>(scale, cpu->rig.deltas[s].rowwise().norm().maxCoeff());
  }
  std::printf("lid fit on %zu vertices: GPU vs CPU max %.3g (largest displacement %.3g)\n", cpu->lid_fit.vertex.size(),
              worst, scale);
  EXPECT_LE(worst, 4e-6 * scale);  // the transfer kernel's tolerance (transfer_test.cpp)
}

// A wider eye than the source's: ICT FaceKit with its eyes held half wide open. The carried blink
// leaves it open; the fit closes it by the move alone (the scale never exceeds 1), so the shapes
// that do not close the lids in the source (eyeWide, jawOpen) come out exactly as carried, and
// the others get the move in proportion to how far they close them: eyeLookDown much of it,
// eyeLookIn (which narrows the eye a little) a small part.
TEST_F(LidFitTest, AWiderEyeClosesByTheMoveAndLeavesTheOtherShapes) {
  const Rig& ict = shared_rig("ict-facekit");
  const Rig wide = ict_with_eyes_held(ict, "eyeWide_L", "eyeWide_R", 0.5f);
  transfer::TransferOptions o;
  o.shapes = {"eyeBlink_L", "eyeBlink_R", "eyeWide_L", "eyeLookIn_L", "eyeLookDown_L", "jawOpen"};
  o.fit_lids = false;
  auto plain = transfer::transfer_rig(ict, wide, o, nullptr);
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  o.fit_lids = true;
  auto fitted = transfer::transfer_rig(ict, wide, o, nullptr, &plain->mapping);
  ASSERT_TRUE(fitted.ok()) << fitted.status().message();
  const transfer::LidFit& fit = fitted->lid_fit;
  EXPECT_TRUE(fit.vertex.empty());  // no scale
  ASSERT_FALSE(fit.move_vertex.empty());
  for (double r : fit.ratio) EXPECT_EQ(r, 1.0);
  expect_blinks_closed_by_the_fit(*plain, *fitted);
  std::map<std::string, double> change = changes_by_the_fit(o.shapes, 2, *plain, *fitted);
  EXPECT_EQ(change["eyeWide_L"], 0.0);
  EXPECT_EQ(change["jawOpen"], 0.0);
  EXPECT_GT(change["eyeLookDown_L"], 0.01);
  EXPECT_LT(change["eyeLookIn_L"], 0.25 * change["eyeLookDown_L"]);
}

// A narrower eye than the source's: ICT FaceKit with its eyes held half closed. The carried blink
// drives the upper lid through the lower one; the fit scales the blink down to the closed gap,
// and each other shape takes that scale's change in proportion to how far it closes the lids in
// the source: eyeWide and jawOpen, which do not close them, come out exactly as carried (when the
// scale reached every shape whole, eyeWide came out shrunk, and a smile's cheek under the eye did
// not come back from the way back of a double transfer).
TEST_F(LidFitTest, ANarrowerEyeScalesTheClosingShapeAndLeavesTheOtherShapes) {
  const Rig& ict = shared_rig("ict-facekit");
  const Rig narrow = ict_with_eyes_held(ict, "eyeBlink_L", "eyeBlink_R", 0.5f);
  transfer::TransferOptions o;
  o.shapes = {"eyeBlink_L", "eyeBlink_R", "eyeWide_L", "eyeLookDown_L", "jawOpen"};
  // The mapping tears around the half-closed lids' separate parts (60 vertices of ICT's lash and
  // occlusion pieces), and the tear fill leaves the fit's vertices as the fit gave them: without
  // the fill both runs carry the same fields but for the fit.
  o.fill_tears = false;
  o.fit_lids = false;
  auto plain = transfer::transfer_rig(ict, narrow, o, nullptr);
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  o.fit_lids = true;
  auto fitted = transfer::transfer_rig(ict, narrow, o, nullptr, &plain->mapping);
  ASSERT_TRUE(fitted.ok()) << fitted.status().message();
  const transfer::LidFit& fit = fitted->lid_fit;
  ASSERT_FALSE(fit.vertex.empty());  // the scale runs
  ASSERT_FALSE(fit.shrink_vertex.empty());
  for (double r : fit.ratio) {
    EXPECT_LT(r, 0.8);  // about half the blink is left to close
    EXPECT_GT(r, 0.2);
  }
  expect_blinks_closed_by_the_fit(*plain, *fitted);
  // The closing shape is scaled whole: at a fitted vertex, its factor times the carried blink.
  const size_t blink = 0;
  const auto v = fit.vertex[fit.vertex.size() / 2];
  const float f = fit.factor[fit.vertex.size() / 2];
  const bool left = narrow.neutral.V(v, 0) > 0;  // ICT FaceKit's left eye is at +x
  const Eigen::RowVector3f carried = plain->rig.deltas[left ? blink : blink + 1].row(v);
  const Eigen::RowVector3f got = fitted->rig.deltas[left ? blink : blink + 1].row(v);
  std::printf("blink at vertex %d: carried %.4f cm, fitted %.4f (factor %.3f)\n", int(v), double(carried.norm()),
              double(got.norm()), double(f));
  EXPECT_LE((got - f * carried).norm(), 1e-5f + 1e-4f * carried.norm());
  std::map<std::string, double> change = changes_by_the_fit(o.shapes, 2, *plain, *fitted);
  EXPECT_EQ(change["eyeWide_L"], 0.0);
  EXPECT_EQ(change["jawOpen"], 0.0);
  EXPECT_GT(change["eyeLookDown_L"], 0.01);
}

// A mesh too coarse to resolve a lid: the far person of `facexfer evaluate`, its skin remeshed by
// rays to ~5k vertices (person-5k-uniform). There a lid landmark's triangle can span the eye (a
// corner under the eye's middle line, another near the brow), and the upper lid's band alone
// moved only part of it: the left outer pair ended 3.1 mm off the source's closed gap after
// eyeBlink_L (measured before the change). With the landmarks' corners on their lids every pair
// comes within 0.5 mm (0.22 mm the worst).
TEST_F(LidFitTest, OnACoarseMeshTheLidLandmarksTakeTheirLidsMove) {
  const Rig& ict = shared_rig("ict-facekit");
  auto target = testing::far_person(5000, /*uniform=*/true);
  ASSERT_TRUE(target.ok()) << target.status().message();
  transfer::TransferOptions o;
  o.shapes = {"eyeBlink_L", "eyeBlink_R"};
  o.fit_lids = false;
  auto plain = transfer::transfer_rig(ict, target->rig, o, nullptr);
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  o.fit_lids = true;
  auto fitted = transfer::transfer_rig(ict, target->rig, o, nullptr, &plain->mapping);
  ASSERT_TRUE(fitted.ok()) << fitted.status().message();
  const std::vector<double> before = lid_misses(*plain), after = lid_misses(*fitted);
  ASSERT_EQ(after.size(), 4u);
  double worst_before = 0;
  for (size_t k = 0; k < 4; ++k) {
    std::printf("person-5k-uniform lid pair %zu: off the source's closed gap by %.2f mm carried, %.2f mm fitted\n", k,
                10 * before[k], 10 * after[k]);
    worst_before = std::max(worst_before, before[k]);
    EXPECT_LE(after[k], 0.05) << "pair " << k;  // cm: the 0.5 mm
  }
  EXPECT_GT(worst_before, 0.05);  // the carried blink leaves a lid open: the fit has work to do
}

TEST_F(LidFitTest, AFaceOntoItselfIsLeftAlone) {
  const Rig& ict = shared_rig("ict-facekit");
  transfer::TransferOptions o;
  o.shapes = {"eyeBlink_L"};
  o.fit_lids = true;
  auto r = transfer::transfer_rig(ict, ict, o, nullptr);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->lid_fit.empty());
  for (double f : r->lid_fit.ratio) EXPECT_NEAR(f, 1.0, 0.01);
  // Without landmarks there is nothing to fit: an error, not a guess.
  EXPECT_FALSE(transfer::fit_lids(ict.neutral, Landmarks{}, ict.deltas, ict.neutral, ict.landmarks, r->mapping).ok());
}

}  // namespace
}  // namespace facexfer
