#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "host/eval/metrics.h"

namespace facexfer::eval {
namespace {

MatrixX3f points() {
  MatrixX3f T(4, 3);
  T << 1, 0, 0, 0, 2, 0, 0, 0, 3, 1, 1, 1;
  return T;
}

TEST(Metrics, EDispIsHundredForNoTransferAndZeroForExact) {
  MatrixX3f T0 = points(), T = T0;
  T.row(0) += Eigen::RowVector3f(0, 0.5f, 0);
  T.row(2) += Eigen::RowVector3f(0.3f, 0, 0);
  EXPECT_DOUBLE_EQ(e_disp_percent(T0, T, T0), 100.0);
  EXPECT_DOUBLE_EQ(e_disp_percent(T, T, T0), 0.0);
  // Half of every displacement: 50 %.
  MatrixX3f half = T0 + 0.5f * (T - T0);
  EXPECT_NEAR(e_disp_percent(half, T, T0), 50.0, 1e-4);
}

TEST(Metrics, E3dDividesByTheDistanceFromTheOrigin) {
  MatrixX3f T = points(), X = T;
  X.row(1) += Eigen::RowVector3f(0.2f, 0, 0);  // |err| = 0.2 at |T| = 2: 10 % on one of 4 points
  EXPECT_NEAR(e3d_percent(X, T), 2.5, 1e-5);
  // The same error far from the origin scores ten times less: why e3D alone proves little.
  MatrixX3f far = T.rowwise() + Eigen::RowVector3f(0, 20, 0), far_x = X.rowwise() + Eigen::RowVector3f(0, 20, 0);
  EXPECT_LT(e3d_percent(far_x, far), 0.3);
}

TEST(Metrics, ProcrustesUndoesASimilarity) {
  MatrixX3f T = points();
  Eigen::Matrix3f R = Eigen::AngleAxisf(0.7f, Eigen::Vector3f(1, 2, 3).normalized()).toRotationMatrix();
  MatrixX3f X = ((2.5f * T * R.transpose()).rowwise() + Eigen::RowVector3f(4, -1, 7));
  MatrixX3f A = procrustes_align(X, T);
  EXPECT_LT((A - T).cwiseAbs().maxCoeff(), 1e-4f);
  MatrixX3f B = procrustes_align(X, T, /*with_scale=*/false);
  EXPECT_GT((B - T).cwiseAbs().maxCoeff(), 0.1f);  // without scale it cannot fit
}

TEST(Metrics, StatsMeanP95Max) {
  std::vector<float> v(100);
  for (int i = 0; i < 100; ++i) v[i] = float(i);
  ErrorStats s = stats(v);
  EXPECT_DOUBLE_EQ(s.mean, 49.5);
  EXPECT_DOUBLE_EQ(s.p95, 95.0);
  EXPECT_DOUBLE_EQ(s.max, 99.0);
}

TEST(Metrics, ComposeNamesEveryMissingShape) {
  Rig rig;
  rig.neutral.V = points();
  rig.names = {"jawOpen", "mouthFunnel"};
  rig.deltas = {MatrixX3f::Ones(4, 3), 2 * MatrixX3f::Ones(4, 3)};
  const Expression& sing = paper_expressions()[4];
  ASSERT_EQ(sing.name, "sing");
  auto d = compose(rig, sing);
  ASSERT_TRUE(d.ok());
  EXPECT_FLOAT_EQ((*d)(0, 0), 0.6f * 1 + 0.6f * 2);
  auto bad = compose(rig, paper_expressions()[1]);  // kiss needs mouthPucker
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("mouthPucker"), std::string::npos);
}

TEST(Metrics, PaperExpressionsAreTheSeven) {
  std::vector<std::string> names;
  for (const auto& e : paper_expressions()) names.push_back(e.name);
  EXPECT_EQ(names, (std::vector<std::string>{"surprise", "kiss", "pain", "angry", "sing", "smile", "sad"}));
}

}  // namespace
}  // namespace facexfer::eval
