// The super-triangles (host/mapping/face_template.h) as data: orientation, the openings rule, and
// that they tile the template's landmark hull minus the mouth and eye openings.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "cpu_reference/classify.h"
#include "host/mapping/face_template.h"

namespace facexfer::mapping {
namespace {

double cross2(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}

Eigen::Vector2d point(int i) { return template_landmarks().row(i).head<2>().cast<double>().transpose(); }

double polygon_area(const std::vector<int>& ring) {
  double a = 0;
  for (size_t k = 0; k < ring.size(); ++k) {
    const Eigen::Vector2d p = point(ring[k]), q = point(ring[(k + 1) % ring.size()]);
    a += p.x() * q.y() - p.y() * q.x();
  }
  return std::abs(a) / 2;
}

std::vector<int> convex_hull() {
  std::vector<int> idx(kNumLandmarks);
  for (int i = 0; i < kNumLandmarks; ++i) idx[i] = i;
  std::sort(idx.begin(), idx.end(), [](int a, int b) {
    return point(a).x() < point(b).x() || (point(a).x() == point(b).x() && point(a).y() < point(b).y());
  });
  std::vector<int> h;
  for (int pass = 0; pass < 2; ++pass) {
    const size_t start = h.size();
    for (int i : idx) {
      while (h.size() >= start + 2 && cross2(point(h[h.size() - 2]), point(h.back()), point(i)) <= 0) h.pop_back();
      h.push_back(i);
    }
    h.pop_back();
    std::reverse(idx.begin(), idx.end());
  }
  return h;
}

bool inside_polygon(const Eigen::Vector2d& p, const std::vector<int>& ring) {
  bool in = false;
  for (size_t k = 0, j = ring.size() - 1; k < ring.size(); j = k++) {
    const Eigen::Vector2d a = point(ring[k]), b = point(ring[j]);
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      in = !in;
  }
  return in;
}

const std::vector<int> kMouth = {60, 61, 62, 63, 64, 65, 66, 67};
const std::vector<int> kRightEye = {36, 37, 38, 39, 40, 41};
const std::vector<int> kLeftEye = {42, 43, 44, 45, 46, 47};

TEST(SuperTriangles, CounterClockwiseDistinctAndInRange) {
  const MatrixX3i& t = super_triangles();
  ASSERT_EQ(t.rows(), kNumSuperTriangles);
  std::set<std::array<int, 3>> seen;
  for (int r = 0; r < t.rows(); ++r) {
    std::array<int, 3> key = {t(r, 0), t(r, 1), t(r, 2)};
    for (int k : key) ASSERT_TRUE(k >= 0 && k < kNumLandmarks) << r;
    EXPECT_GT(cross2(point(key[0]), point(key[1]), point(key[2])), 0) << "super-triangle " << r << " is not CCW";
    std::sort(key.begin(), key.end());
    EXPECT_TRUE(seen.insert(key).second) << "super-triangle " << r << " repeats another";
  }
}

// Upper and lower lip never share a piece, nor upper and lower lid, and no piece lies inside an
// opening (all three corners on one opening's ring).
TEST(SuperTriangles, NoPieceSpansAnOpening) {
  const MatrixX3i& t = super_triangles();
  auto has = [&](int r, std::initializer_list<int> set) {
    for (int k = 0; k < 3; ++k)
      if (std::find(set.begin(), set.end(), t(r, k)) != set.end()) return true;
    return false;
  };
  auto all_in = [&](int r, const std::vector<int>& ring) {
    for (int k = 0; k < 3; ++k)
      if (std::find(ring.begin(), ring.end(), t(r, k)) == ring.end()) return false;
    return true;
  };
  for (int r = 0; r < t.rows(); ++r) {
    EXPECT_FALSE(has(r, {49, 50, 51, 52, 53, 61, 62, 63}) && has(r, {55, 56, 57, 58, 59, 65, 66, 67})) << r;
    EXPECT_FALSE(has(r, {37, 38}) && has(r, {40, 41})) << r;
    EXPECT_FALSE(has(r, {43, 44}) && has(r, {46, 47})) << r;
    EXPECT_FALSE(all_in(r, kMouth) || all_in(r, kRightEye) || all_in(r, kLeftEye)) << r;
  }
}

// Area: the pieces' areas add up to the hull's minus the openings' (so, with no overlap, they
// cover it); sampling: every grid point strictly inside the hull and outside the openings lies in
// exactly one piece (no overlap, no gap), and none in an opening.
TEST(SuperTriangles, TileTheHullMinusTheOpenings) {
  const MatrixX3i& t = super_triangles();
  const std::vector<int> hull = convex_hull();
  double sum = 0;
  for (int r = 0; r < t.rows(); ++r) sum += cross2(point(t(r, 0)), point(t(r, 1)), point(t(r, 2))) / 2;
  const double expected =
      polygon_area(hull) - polygon_area(kMouth) - polygon_area(kRightEye) - polygon_area(kLeftEye);
  std::printf("hull %.4f - openings = %.4f, pieces %.4f (template units^2), hull of %zu points\n",
              polygon_area(hull), expected, sum, hull.size());
  EXPECT_NEAR(sum, expected, 1e-6 * expected);

  auto strictly_inside = [&](const Eigen::Vector2d& p, int r, double eps) {
    return cross2(point(t(r, 0)), point(t(r, 1)), p) > eps && cross2(point(t(r, 1)), point(t(r, 2)), p) > eps &&
           cross2(point(t(r, 2)), point(t(r, 0)), p) > eps;
  };
  auto touching = [&](const Eigen::Vector2d& p, int r, double eps) {
    return cross2(point(t(r, 0)), point(t(r, 1)), p) > -eps && cross2(point(t(r, 1)), point(t(r, 2)), p) > -eps &&
           cross2(point(t(r, 2)), point(t(r, 0)), p) > -eps;
  };
  int tested = 0, in_openings = 0;
  for (double y = -8; y <= 7; y += 0.05)
    for (double x = -8; x <= 8; x += 0.05) {
      const Eigen::Vector2d p(x, y);
      if (!inside_polygon(p, hull)) continue;
      int strict = 0, touch = 0;
      for (int r = 0; r < t.rows(); ++r) {
        strict += strictly_inside(p, r, 1e-9);
        touch += touching(p, r, 1e-9);
      }
      if (inside_polygon(p, kMouth) || inside_polygon(p, kRightEye) || inside_polygon(p, kLeftEye)) {
        ++in_openings;
        EXPECT_EQ(strict, 0) << "an opening is covered at " << x << ", " << y;
        continue;
      }
      if (touch == 1) ++tested;
      EXPECT_LE(strict, 1) << "pieces overlap at " << x << ", " << y;
      EXPECT_GE(touch, 1) << "gap at " << x << ", " << y;
    }
  std::printf("%d grid points in exactly one piece, %d in the openings\n", tested, in_openings);
  EXPECT_GT(tested, 50000);
  EXPECT_GT(in_openings, 100);
}

// The classify kernel's reference over the template: each piece's centroid is labelled with it.
TEST(SuperTriangles, CentroidsClassifyToTheirPiece) {
  const MatrixX3i& t = super_triangles();
  MatrixX3f pts(t.rows(), 3);
  for (int r = 0; r < t.rows(); ++r)
    pts.row(r) = (template_landmarks().row(t(r, 0)) + template_landmarks().row(t(r, 1)) +
                  template_landmarks().row(t(r, 2))) / 3;
  std::vector<int32_t> label;
  MatrixX3f bary;
  const MatrixX2f corners = template_landmarks().leftCols<2>();
  ref::classify(pts, -1e30f, corners, t, label, bary);
  for (int r = 0; r < t.rows(); ++r) {
    EXPECT_EQ(label[r], r);
    EXPECT_NEAR(bary(r, 0), 1.0f / 3, 1e-4);
  }
}

}  // namespace
}  // namespace facexfer::mapping
