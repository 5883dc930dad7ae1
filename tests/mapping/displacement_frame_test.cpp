// The displacement frame of the mapping (host/mapping/build_mapping.h): one rotation and scale
// for the whole face, from the upper face's landmarks, with the units rule of kScaleAuto.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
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

// The turn comes from the eye corners and the nose bridge: a jaw, a mouth and brows of another
// shape do not tilt it.
TEST(DisplacementFrame, IgnoresTheJawAndMouth) {
  const MatrixX3f src = ict_landmarks();
  MatrixX3f tgt = src;
  for (int i = 0; i < 17; ++i) tgt.row(i) += Eigen::RowVector3f(0, -1.5f, 2.0f);   // a longer, forward jaw
  for (int i = 48; i < 68; ++i) tgt.row(i) += Eigen::RowVector3f(0, -0.5f, 1.0f);  // fuller lips
  for (int i = 17; i < 27; ++i) tgt.row(i) += Eigen::RowVector3f(0, 0.4f * float(i % 2), 0.3f);  // higher, heavier brows
  for (int i : {37, 38, 43, 44}) tgt.row(i) += Eigen::RowVector3f(0, 0.2f, 0.1f);  // fuller upper lids
  auto f = mapping::displacement_frame(src, tgt, mapping::kScaleAuto);
  ASSERT_TRUE(f.ok()) << f.status().message();
  EXPECT_LT((f->rotation - Eigen::Matrix3d::Identity()).norm(), 1e-5);
  EXPECT_NEAR(f->scale, 1.0, 1e-6);
}

// There and back: the size ratio is exactly inverted and the turn undone, for faces of other
// shapes (a transfer onto a face and back onto the first scales displacements by 1; Umeyama's
// scale, which shrinks with the misfit, gives 0.984 here).
TEST(DisplacementFrame, TheFacesSwappedGiveTheInverse) {
  const MatrixX3f src = ict_landmarks();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 0.5).normalized()).toRotationMatrix();
  MatrixX3f tgt = moved(src, 0.02, R, Eigen::Vector3d(0.1, 0.2, -0.3));  // a face in metres, turned
  // Another shape: every landmark off by up to a twentieth of the eye corners' distance.
  const float eye = 0.02f * (src.row(36) - src.row(45)).norm();
  for (Eigen::Index i = 0; i < tgt.rows(); ++i)
    tgt.row(i) += 0.05f * eye * Eigen::RowVector3f(std::sin(1.3f * float(i)), std::cos(2.1f * float(i)), std::sin(0.7f * float(i) + 1));
  auto there = mapping::displacement_frame(src, tgt, mapping::kScaleAuto);
  auto back = mapping::displacement_frame(tgt, src, mapping::kScaleAuto);
  ASSERT_TRUE(there.ok() && back.ok());
  EXPECT_NEAR(there->scale * back->scale, 1.0, 1e-9);
  EXPECT_NEAR(there->size_ratio, 0.02, 0.002);  // a change of units: scaled
  EXPECT_LT((there->rotation * back->rotation - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  EXPECT_LT((there->rotation - R).norm(), 0.1);
  // Umeyama's scale, for comparison: the product falls short of 1.
  Eigen::Matrix3Xd a(3, 31), b(3, 31);
  for (int i = 0; i < 31; ++i) {
    a.col(i) = src.row(17 + i).transpose().cast<double>();
    b.col(i) = tgt.row(17 + i).transpose().cast<double>();
  }
  const double u_there = std::cbrt(Eigen::umeyama(a, b, true).topLeftCorner<3, 3>().determinant());
  const double u_back = std::cbrt(Eigen::umeyama(b, a, true).topLeftCorner<3, 3>().determinant());
  std::printf("  size ratio there x back: %.6f (Umeyama's: %.6f)\n", there->scale * back->scale, u_there * u_back);
  EXPECT_LT(u_there * u_back, 1 - 1e-3);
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
