// The lid fit (host/transfer/lid_fit.h): ICT FaceKit's blinks onto shared meshes whose eyes open
// differently from ICT's. With the fit the lid gaps after a blink come within 0.5 mm of the
// source's closed gap at every lid pair; the fit runs through the transfer kernel's maps, so the GPU path gives
// what the CPU reference gives; a face onto itself is left alone.
#include <gtest/gtest.h>

#include <cstdio>

#include "host/io/rig.h"
#include "host/transfer/lid_fit.h"
#include "host/transfer/quality.h"
#include "host/transfer/transfer_rig.h"
#include "tests/common/test_data.h"
#include "tests/common/vk_fixture.h"
#include "tests/transfer/assets.h"

namespace facexfer {
namespace {

using testing::shared_rig;

class LidFitTest : public testing::VulkanTest {};

Rig target_with_sidecar(const std::string& relative, const std::string& sidecar) {
  io::LoadRigOptions lo;
  lo.landmarks = testing::source_dir() / "tests/data/landmarks" / sidecar;
  auto r = io::load_rig(testing::data_path(relative), lo);
  EXPECT_TRUE(r.ok()) << relative << ": " << r.status().message();
  return r.ok() ? std::move(r).value() : Rig{};
}

// |gap - expected| per lid pair for the two blinks (the pairs each one closes), in target units.
std::vector<double> lid_misses(const transfer::TransferResult& r) {
  std::vector<double> miss;
  for (const transfer::ShapeQuality& q : r.quality) {
    const bool left = q.name == "eyeBlink_L";
    for (int pi : left ? std::vector<int>{2, 3} : std::vector<int>{0, 1})
      miss.push_back(std::abs(q.gaps[size_t(pi)].gap - q.gaps[size_t(pi)].expected_gap));
  }
  return miss;
}

TEST_F(LidFitTest, BlinksCloseNearerTheSourcesGap) {
  const Rig& ict = shared_rig("ict-facekit");
  const std::vector<std::pair<std::string, std::string>> targets = {
      {"lee-perry-smith/LeePerrySmith.obj", "lee-perry-smith.landmarks.json"},
      {"jeeliz-boy", "jeeliz-boy.landmarks.json"}};
  for (const auto& [path, sidecar] : targets) {
    const Rig target = target_with_sidecar(path, sidecar);
    ASSERT_FALSE(target.landmarks.empty()) << path;
    transfer::TransferOptions o;
    o.shapes = {"eyeBlink_L", "eyeBlink_R"};
    auto plain = transfer::transfer_rig(ict, target, o, nullptr);
    ASSERT_TRUE(plain.ok()) << plain.status().message();
    EXPECT_TRUE(plain->lid_fit.empty());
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
    // Shapes that do not touch the eyes are not changed by the fit.
    transfer::TransferOptions jaw;
    jaw.shapes = {"jawOpen"};
    jaw.quality = false;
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
  const Rig target = target_with_sidecar("lee-perry-smith/LeePerrySmith.obj", "lee-perry-smith.landmarks.json");
  transfer::TransferOptions o;
  o.shapes = {"eyeBlink_L", "eyeBlink_R", "eyeSquint_L", "eyeWide_R"};
  o.fit_lids = true;
  o.quality = false;
  auto cpu = transfer::transfer_rig(ict, target, o, nullptr);
  ASSERT_TRUE(cpu.ok()) << cpu.status().message();
  auto gpu = transfer::transfer_rig(ict, target, o, &device(), &cpu->mapping);
  ASSERT_TRUE(gpu.ok()) << gpu.status().message();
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
