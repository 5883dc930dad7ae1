#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "host/mesh/adjacency.h"

namespace facexfer {
namespace {

// Two triangles sharing the edge 1-2, plus an isolated vertex 4:
//
//   0 ---- 1
//    \  0 / \          triangle 0 = (0, 2, 1)
//     \  / 1 \         triangle 1 = (1, 2, 3)
//      2 ---- 3     4
MatrixX3i two_triangles() {
  MatrixX3i F(2, 3);
  F << 0, 2, 1, 1, 2, 3;
  return F;
}

TEST(Adjacency, VertexFacesListsIncidentTrianglesInOrder) {
  Csr c = vertex_faces(two_triangles(), 5);
  EXPECT_EQ(c.offsets, (std::vector<int32_t>{0, 1, 3, 5, 6, 6}));
  EXPECT_EQ(c.items, (std::vector<int32_t>{0, 0, 1, 0, 1, 1}));
  EXPECT_EQ(c.size(4), 0);
}

TEST(Adjacency, VertexNeighborsAreSortedAndUnique) {
  Csr c = vertex_neighbors(two_triangles(), 5);
  auto of = [&](int v) { return std::vector<int32_t>(c.items.begin() + c.offsets[v], c.items.begin() + c.offsets[v + 1]); };
  EXPECT_EQ(of(0), (std::vector<int32_t>{1, 2}));
  EXPECT_EQ(of(1), (std::vector<int32_t>{0, 2, 3}));
  EXPECT_EQ(of(2), (std::vector<int32_t>{0, 1, 3}));
  EXPECT_EQ(of(3), (std::vector<int32_t>{1, 2}));
  EXPECT_TRUE(of(4).empty());
}

// A degenerate triangle repeating a vertex must not list that triangle twice for it.
TEST(Adjacency, DegenerateTriangleCountsOnce) {
  MatrixX3i F(1, 3);
  F << 0, 0, 1;
  Csr c = vertex_faces(F, 2);
  EXPECT_EQ(c.offsets, (std::vector<int32_t>{0, 1, 2}));
}

// Distances along edges: the shorter of two ways, each edge its length; the radius stops the
// search; an isolated vertex stays out of reach.
TEST(Adjacency, EdgePathDistancesTakeTheShortestWayWithinTheRadius) {
  MatrixX3f V(5, 3);
  V << 0, 1, 0,  1, 1, 0,  0, 0, 0,  0, -3, 0,  9, 9, 9;
  const Csr c = vertex_neighbors(two_triangles(), 5);
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<float> d = edge_path_distances(c, V, {0}, 10.0f);
  EXPECT_FLOAT_EQ(d[0], 0.0f);
  EXPECT_FLOAT_EQ(d[1], 1.0f);
  EXPECT_FLOAT_EQ(d[2], 1.0f);
  EXPECT_FLOAT_EQ(d[3], 4.0f);  // through 2 (1 + 3), not through 1 (1 + sqrt 17)
  EXPECT_EQ(d[4], inf);
  d = edge_path_distances(c, V, {0}, 2.0f);
  EXPECT_EQ(d[3], inf);
  d = edge_path_distances(c, V, {0, 3}, 10.0f);  // several seeds: the nearest counts
  EXPECT_FLOAT_EQ(d[2], 1.0f);
  EXPECT_FLOAT_EQ(d[1], 1.0f);
  d = edge_path_distances(c, V, {3}, 10.0f);
  EXPECT_FLOAT_EQ(d[2], 3.0f);
  EXPECT_FLOAT_EQ(d[1], std::sqrt(17.0f));
}

}  // namespace
}  // namespace facexfer

namespace facexfer {
namespace {

// Two triangles cut apart along their shared edge (each with its own copies of the edge's
// vertices, as a UV seam is exported), and a third triangle elsewhere.
TEST(Components, WeldedJoinsSeamCopiesOnly) {
  Mesh m;
  m.V.resize(9, 3);
  m.V << 0, 0, 0,  1, 0, 0,  0, 1, 0,     // triangle A
         1, 0, 0,  1, 1, 0,  0, 1, 0,     // triangle B: copies of A's (1,0,0) and (0,1,0)
         5, 5, 5,  6, 5, 5,  5, 6, 5;     // triangle C, apart
  m.F.resize(3, 3);
  m.F << 0, 1, 2,  3, 4, 5,  6, 7, 8;
  int32_t plain = 0, welded = 0;
  const std::vector<int32_t> a = connected_components(m, &plain);
  const std::vector<int32_t> b = welded_components(m, 1e-6, &welded);
  EXPECT_EQ(plain, 3);
  EXPECT_EQ(welded, 2);
  for (int v = 0; v < 6; ++v) EXPECT_EQ(b[v], b[0]) << v;
  for (int v = 6; v < 9; ++v) EXPECT_NE(b[v], b[0]) << v;
  // A copy moved by more than the tolerance is another vertex.
  m.V(3, 0) += 1e-3f;
  welded_components(m, 1e-6, &welded);
  EXPECT_EQ(welded, 2);  // still joined through (0,1,0)
  m.V(5, 1) += 1e-3f;
  welded_components(m, 1e-6, &welded);
  EXPECT_EQ(welded, 3);
}

}  // namespace
}  // namespace facexfer
