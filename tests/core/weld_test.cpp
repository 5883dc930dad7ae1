// host/mesh/weld.h: copies at one position become one vertex, and come back on every copy.
#include <gtest/gtest.h>

#include "host/mesh/weld.h"

namespace facexfer {
namespace {

// Two triangles of a unit square, written as two pieces (the diagonal's ends copied), plus a
// lone vertex at the same place as a corner of the second piece.
Mesh split_square() {
  Mesh m;
  m.V.resize(7, 3);
  m.V << 0, 0, 0,  // 0  first piece
      1, 0, 0,     // 1
      1, 1, 0,     // 2
      1, 1, 0,     // 3  second piece: copy of 2
      0, 1, 0,     // 4
      0, 0, 0,     // 5  copy of 0
      0, 1, 0;     // 6  on no triangle, at 4's place
  m.F.resize(2, 3);
  m.F << 0, 1, 2, 3, 4, 5;
  return m;
}

TEST(Weld, CopiesAtOnePlaceAreOneVertexAndComeBackOnEveryCopy) {
  const Mesh m = split_square();
  const Weld w = weld_coincident(m);
  EXPECT_EQ(w.copies(), 3);
  EXPECT_EQ(w.first, (std::vector<int32_t>{0, 1, 2, 4}));
  EXPECT_EQ(w.to_welded, (std::vector<int32_t>{0, 1, 2, 2, 3, 0, 3}));
  const Mesh welded = w.welded(m);
  ASSERT_EQ(welded.num_vertices(), 4);
  ASSERT_EQ(welded.num_faces(), 2);
  EXPECT_EQ(welded.F.row(0), Eigen::RowVector3i(0, 1, 2));
  EXPECT_EQ(welded.F.row(1), Eigen::RowVector3i(2, 3, 0));  // the square's second half, on shared corners
  EXPECT_EQ(welded.V.row(3), m.V.row(4));
  MatrixX3f field(7, 3);
  for (int v = 0; v < 7; ++v) field.row(v) = Eigen::RowVector3f(float(v), float(10 * v), 0);
  const MatrixX3f r = w.restrict(field);
  ASSERT_EQ(r.rows(), 4);
  EXPECT_EQ(r.row(2), field.row(2));  // the first copy's row
  const MatrixX3f back = w.expand(r);
  ASSERT_EQ(back.rows(), 7);
  EXPECT_EQ(back.row(3), field.row(2));
  EXPECT_EQ(back.row(5), field.row(0));
  EXPECT_EQ(back.row(6), field.row(4));
}

TEST(Weld, CopiesWeldOnlyWhereAllowed) {
  const Mesh m = split_square();
  // 5 may not weld with 0 (a cut's two sides); the rest as before.
  const Weld w = weld_coincident(m, [](int32_t a, int32_t b) { return !(a == 0 && b == 5); });
  EXPECT_EQ(w.copies(), 2);
  EXPECT_NE(w.to_welded[0], w.to_welded[5]);
  EXPECT_EQ(w.to_welded[2], w.to_welded[3]);
  // A mesh without copies is its own weld.
  Mesh one;
  one.V = m.V.topRows(3);
  one.F = m.F.topRows(1);
  const Weld none = weld_coincident(one);
  EXPECT_EQ(none.copies(), 0);
  EXPECT_EQ(none.to_welded, (std::vector<int32_t>{0, 1, 2}));
}

}  // namespace
}  // namespace facexfer
