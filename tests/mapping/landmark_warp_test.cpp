// The landmark warp of the mapping (host/mapping/landmark_warp.h): the thin plate, the symmetric
// similarity, and the inverse-consistent carry against the one-way spline, on the shared meshes'
// real landmarks.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>

#include "host/mapping/landmark_warp.h"
#include "tests/mapping/mapping_fixture.h"

namespace facexfer {
namespace {

using testing::ict_neutral;
using testing::landmarked_shared_meshes;
using testing::LandmarkedMesh;

double spread(const MatrixX3f& p) { return (p.colwise().maxCoeff() - p.colwise().minCoeff()).cast<double>().norm(); }

// Each face's own vertices, every 7th (a few thousand points from forehead to neck).
std::vector<Eigen::Vector3d> sample(const Mesh& mesh) {
  std::vector<Eigen::Vector3d> p;
  for (Eigen::Index v = 0; v < mesh.V.rows(); v += 7) p.push_back(mesh.V.row(v).transpose().cast<double>());
  return p;
}

TEST(LandmarkWarp, ThinPlateIsExactAtItsPointsAndItsJacobianIsItsDerivative) {
  const LandmarkedMesh& ict = ict_neutral();
  for (const LandmarkedMesh& t : landmarked_shared_meshes()) {
    const MatrixX3f a = landmark_positions(t.mesh, t.landmarks), b = landmark_positions(ict.mesh, ict.landmarks);
    auto tp = mapping::fit_thin_plate(a, b);
    ASSERT_TRUE(tp.ok()) << t.name << ": " << tp.status().message();
    double worst = 0;
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
      // A coincident pair (a closed mouth's inner lips) keeps the first: compare with that one.
      Eigen::Index first = i;
      for (Eigen::Index j = 0; j < i; ++j)
        if ((a.row(j) - a.row(i)).norm() <= 1e-6 * spread(a)) {
          first = j;
          break;
        }
      worst = std::max(worst, (tp->apply(a.row(i).transpose().cast<double>()) -
                               b.row(first).transpose().cast<double>()).norm());
    }
    EXPECT_LT(worst, 1e-5 * spread(b)) << t.name;
    // Central differences at a point between the landmarks.
    const Eigen::Vector3d p = 0.5 * (a.row(30) + a.row(8)).transpose().cast<double>();
    const double h = 1e-5 * spread(a);
    Eigen::Matrix3d numeric;
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d e = Eigen::Vector3d::Unit(j) * h;
      numeric.col(j) = (tp->apply(p + e) - tp->apply(p - e)) / (2 * h);
    }
    Eigen::Matrix3d J;
    const Eigen::Vector3d f = tp->apply(p, &J);
    EXPECT_LT((J - numeric).norm(), 1e-5 * numeric.norm()) << t.name;
    EXPECT_LT((f - tp->apply(p)).norm(), 1e-12 * spread(b)) << t.name;
  }
}

TEST(LandmarkWarp, SymmetricSimilarityIsInvertedBySwappingItsSets) {
  const LandmarkedMesh& ict = ict_neutral();
  const MatrixX3f a = landmark_positions(ict.mesh, ict.landmarks);
  for (const LandmarkedMesh& t : landmarked_shared_meshes()) {
    const MatrixX3f b = landmark_positions(t.mesh, t.landmarks);
    const mapping::Similarity ab = mapping::symmetric_similarity(a, b), ba = mapping::symmetric_similarity(b, a);
    const Eigen::Matrix4d product = ba.matrix() * ab.matrix();
    EXPECT_LT((product - Eigen::Matrix4d::Identity()).norm(), 1e-9 * (1 + ab.matrix().norm())) << t.name;
    EXPECT_GT(ab.rotation.determinant(), 0) << t.name;
  }
}

// The contract of Carry::kThinPlate: the carry from B into A undoes the carry from A into B, on
// every pair of shared faces (ICT FaceKit against each, each against ICT FaceKit), for points
// all over the head. The one-way spline, for comparison, brings the points back off by
// 1.8e-3 (MediaPipe) to 8.4e-2 (fox) of the face's landmark spread on average (printed); the
// bound here is 1e-6 of it, so a one-way carry fails it.
TEST(LandmarkWarp, InverseConsistentCarryUndoesItselfOneWayDoesNot) {
  const LandmarkedMesh& ict = ict_neutral();
  const MatrixX3f ict_lm = landmark_positions(ict.mesh, ict.landmarks);
  for (const LandmarkedMesh& t : landmarked_shared_meshes()) {
    if (t.name == ict.name) continue;
    const MatrixX3f t_lm = landmark_positions(t.mesh, t.landmarks);
    const double size = spread(t_lm);
    auto to_ict = mapping::LandmarkWarp::inverse_consistent(ict_lm, t_lm);  // target t -> source ICT
    auto to_t = mapping::LandmarkWarp::inverse_consistent(t_lm, ict_lm);    // target ICT -> source t
    auto to_ict_1 = mapping::LandmarkWarp::one_way(ict_lm, t_lm);
    auto to_t_1 = mapping::LandmarkWarp::one_way(t_lm, ict_lm);
    ASSERT_TRUE(to_ict.ok() && to_t.ok() && to_ict_1.ok() && to_t_1.ok()) << t.name;
    double worst = 0, mean_one_way = 0;
    const std::vector<Eigen::Vector3d> points = sample(t.mesh);
    for (const Eigen::Vector3d& p : points) {
      worst = std::max(worst, (to_t->apply(to_ict->apply(p)) - p).norm());
      mean_one_way += (to_t_1->apply(to_ict_1->apply(p)) - p).norm() / double(points.size());
    }
    std::printf("%s: back and forth, worst %.2e of the face (inverse consistent), mean %.2e (one way)\n",
                t.name.c_str(), worst / size, mean_one_way / size);
    EXPECT_LT(worst, 1e-6 * size) << t.name;
    EXPECT_GT(mean_one_way, 1e-3 * size) << t.name;  // the property is not a given
    // Both are exact at the landmarks (up to float rounding of the result).
    for (Eigen::Index i = 0; i < 48; ++i)  // 48-67: a closed mouth's inner lips may coincide
      EXPECT_LT((to_ict->apply(t_lm.row(i).transpose().cast<double>()) -
                 ict_lm.row(i).transpose().cast<double>()).norm(), 1e-5 * spread(ict_lm))
          << t.name << " landmark " << i;
  }
}

TEST(LandmarkWarp, ApplyAllMatchesApplyAndCountsNoFallbackOnAFace) {
  const LandmarkedMesh& ict = ict_neutral();
  const LandmarkedMesh* found = testing::landmarked_shared_mesh("jeeliz-boy");
  ASSERT_NE(found, nullptr);
  const LandmarkedMesh& boy = *found;
  auto w = mapping::LandmarkWarp::inverse_consistent(landmark_positions(ict.mesh, ict.landmarks),
                                                     landmark_positions(boy.mesh, boy.landmarks));
  ASSERT_TRUE(w.ok());
  MatrixX3f p = boy.mesh.V;
  EXPECT_EQ(w->apply_all(p), 0);
  for (Eigen::Index v = 0; v < p.rows(); v += 101)
    EXPECT_EQ(p.row(v), w->apply(boy.mesh.V.row(v).transpose().cast<double>()).cast<float>().transpose()) << v;
}

TEST(LandmarkWarp, DegenerateLandmarksAreAnError) {
  MatrixX3f flat = MatrixX3f::Zero(68, 3);
  for (Eigen::Index i = 0; i < 68; ++i) flat.row(i) << float(i % 9), float(i / 9), 0;  // one plane
  const LandmarkedMesh& ict = ict_neutral();
  const MatrixX3f lm = landmark_positions(ict.mesh, ict.landmarks);
  auto w = mapping::LandmarkWarp::inverse_consistent(lm, flat);
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.status().message().find("degenerate"), std::string::npos) << w.status().message();
  EXPECT_FALSE(mapping::fit_thin_plate(MatrixX3f::Zero(68, 3), lm).ok());
}

}  // namespace
}  // namespace facexfer
