// The displacement frame of the mapping (host/mapping/build_mapping.h): one rotation and scale
// for the whole face, from the upper face's landmarks, with the units rule of kScaleAuto.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <limits>

#include "host/io/rig.h"
#include "host/mapping/build_mapping.h"
#include "tests/common/test_data.h"

namespace facexfer {
namespace {

using testing::data_path;

MatrixX3f ict_landmarks() {
  auto rig = io::load_rig(data_path("ict-facekit"));
  EXPECT_TRUE(rig.ok()) << rig.status().message();
  return landmark_positions(rig->neutral, rig->landmarks);
}

MatrixX3f moved(const MatrixX3f& p, double scale, const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  MatrixX3f out(p.rows(), 3);
  for (Eigen::Index i = 0; i < p.rows(); ++i)
    out.row(i) = (scale * R * p.row(i).transpose().cast<double>() + t).cast<float>().transpose();
  return out;
}

TEST(DisplacementFrame, RecoversTheRotationAndAppliesTheUnitsRule) {
  const MatrixX3f src = ict_landmarks();
  ASSERT_EQ(src.rows(), 68);
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  const Eigen::Vector3d t(3, -1, 20);
  struct Case {
    double size, option, expected_scale;
  };
  // A smaller face in the same units keeps displacement lengths (auto); a face 100 x larger
  // (centimetres -> 0.1 mm units, or metres -> cm read the other way) is a change of units.
  for (const Case c : {Case{0.8, mapping::kScaleAuto, 1.0}, Case{1.9, mapping::kScaleAuto, 1.0},
                       Case{100, mapping::kScaleAuto, 100}, Case{0.01, mapping::kScaleAuto, 0.01},
                       Case{0.8, mapping::kScaleBySize, 0.8}, Case{0.8, 2.5, 2.5}}) {
    auto f = mapping::displacement_frame(src, moved(src, c.size, R, t), c.option);
    ASSERT_TRUE(f.ok()) << f.status().message();
    EXPECT_NEAR(f->size_ratio, c.size, 1e-4 * c.size);
    EXPECT_NEAR(f->scale, c.expected_scale, 1e-4 * c.expected_scale) << "size " << c.size << " option " << c.option;
    EXPECT_LT((f->rotation - R).norm(), 1e-4);
  }
}

// The pose comes from brows, nose and eyes (17-47): a jaw and mouth of another shape do not
// tilt it.
TEST(DisplacementFrame, IgnoresTheJawAndMouth) {
  const MatrixX3f src = ict_landmarks();
  MatrixX3f tgt = src;
  for (int i = 0; i < 17; ++i) tgt.row(i) += Eigen::RowVector3f(0, -1.5f, 2.0f);   // a longer, forward jaw
  for (int i = 48; i < 68; ++i) tgt.row(i) += Eigen::RowVector3f(0, -0.5f, 1.0f);  // fuller lips
  auto f = mapping::displacement_frame(src, tgt, mapping::kScaleAuto);
  ASSERT_TRUE(f.ok()) << f.status().message();
  EXPECT_LT((f->rotation - Eigen::Matrix3d::Identity()).norm(), 1e-5);
  EXPECT_NEAR(f->scale, 1.0, 1e-6);
}

TEST(DisplacementFrame, RejectsBadLandmarks) {
  const MatrixX3f src = ict_landmarks();
  EXPECT_FALSE(mapping::displacement_frame(src, src.topRows(60), mapping::kScaleAuto).ok());
  MatrixX3f bad = src;
  bad(20, 1) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(mapping::displacement_frame(src, bad, mapping::kScaleAuto).ok());
  MatrixX3f flat = MatrixX3f::Zero(68, 3);  // every landmark at one point
  const auto f = mapping::displacement_frame(src, flat, mapping::kScaleAuto);
  EXPECT_FALSE(f.ok());
}

}  // namespace
}  // namespace facexfer
