// OBJ reader and writer on tiny hand-made meshes, and the shared real meshes.
#include <gtest/gtest.h>

#include <chrono>

#include "host/io/obj.h"
#include "tests/common/test_data.h"
#include "tests/io/io_test_util.h"

namespace facexfer {
namespace {

using testing::data_path;

Mesh parse(const std::string& text) {
  auto r = io::parse_obj(text, "test.obj");
  EXPECT_TRUE(r.ok()) << r.status().message();
  return r.ok() ? std::move(r).value() : Mesh{};
}

//  4---3
//  |  /|    one quad 1 2 3 4 (OBJ numbering) is split from its first corner into
//  | / |    (1 2 3) and (1 3 4); both triangles remember polygon 0.
//  1---2
TEST(ioObj, QuadIsSplitFromItsFirstCornerAndRemembered) {
  Mesh m = parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
  ASSERT_EQ(m.num_vertices(), 4);
  ASSERT_EQ(m.num_faces(), 2);
  EXPECT_EQ(m.F.row(0), Eigen::RowVector3i(0, 1, 2));
  EXPECT_EQ(m.F.row(1), Eigen::RowVector3i(0, 2, 3));
  EXPECT_EQ(m.face_polygon, (std::vector<int32_t>{0, 0}));
  EXPECT_EQ(m.polygon_sizes, (std::vector<int32_t>{4}));
}

//      3
//    /   \      a pentagon and a triangle: the pentagon fans into three triangles from
//   4     2     corner 1, the triangle (1 2 6) keeps its own polygon number.
//    \   /
//   5-1-6
TEST(ioObj, NgonIsFanSplitNextToATriangle) {
  Mesh m = parse("v 0 0 0\nv 1 1 0\nv 0 2 0\nv -1 1 0\nv -1 0 0\nv 1 0 0\nf 1 2 3 4 5\nf 1 6 2\n");
  ASSERT_EQ(m.num_faces(), 4);
  EXPECT_EQ(m.F.row(0), Eigen::RowVector3i(0, 1, 2));
  EXPECT_EQ(m.F.row(1), Eigen::RowVector3i(0, 2, 3));
  EXPECT_EQ(m.F.row(2), Eigen::RowVector3i(0, 3, 4));
  EXPECT_EQ(m.F.row(3), Eigen::RowVector3i(0, 5, 1));
  EXPECT_EQ(m.face_polygon, (std::vector<int32_t>{0, 0, 0, 1}));
  EXPECT_EQ(m.polygon_sizes, (std::vector<int32_t>{5, 3}));
}

// Negative indices count back from the last vertex read so far: after four vertices,
// "f -4 -3 -2" is (1 2 3); after a fifth, "-1" is vertex 5.
TEST(ioObj, NegativeIndicesCountBackFromTheLastVertexSoFar) {
  Mesh m = parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf -4 -3 -2\nv 2 2 0\nf -5 -2 -1\n");
  ASSERT_EQ(m.num_faces(), 2);
  EXPECT_EQ(m.F.row(0), Eigen::RowVector3i(0, 1, 2));
  EXPECT_EQ(m.F.row(1), Eigen::RowVector3i(0, 3, 4));
}

// Groups are the vertex sets of their faces; a group named twice merges; "g" before any face
// (as Maya writes "g default") is dropped.
//   1---2---3
//   |   | \ |     the left quad (4 5 2 1) is in "left"; the right quad's triangles are (5 6 3) in
//   4---5---6     "right" and (5 3 2) in "left" again: left = 1 2 3 4 5, right = 3 5 6.
TEST(ioObj, GroupsCollectTheVerticesOfTheirFaces) {
  Mesh m = parse("g default\nv 0 1 0\nv 1 1 0\nv 2 1 0\nv 0 0 0\nv 1 0 0\nv 2 0 0\n"
                 "g left\nf 4 5 2 1\ng right\nf 5 6 3\no left\nf 5 3 2\n");
  ASSERT_EQ(m.groups.size(), 2u);
  EXPECT_EQ(m.groups[0].name, "left");
  EXPECT_EQ(m.groups[0].vertices, (std::vector<int32_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(m.groups[1].name, "right");
  EXPECT_EQ(m.groups[1].vertices, (std::vector<int32_t>{2, 4, 5}));
}

TEST(ioObj, VertexColoursAreKeptWhenEveryVertexHasOne) {
  Mesh m = parse("v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nf 1 2 3\n");
  ASSERT_TRUE(m.has_colors());
  EXPECT_EQ(m.C.row(1), Eigen::RowVector3f(0, 1, 0));
  Mesh partial = parse("v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0 0 0 1\nf 1 2 3\n");
  EXPECT_FALSE(partial.has_colors());  // all or nothing
}

// v, v/vt, v//vn and v/vt/vn on one mesh; UVs survive only if every corner has one.
TEST(ioObj, AllCornerFormsParse) {
  const std::string head = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n";
  Mesh a = parse(head + "f 1 2 3\n");
  Mesh b = parse(head + "f 1/1 2/2 3/3\n");
  Mesh c = parse(head + "f 1//1 2//1 3//1\n");
  Mesh d = parse(head + "f 1/1/1 2/2/1 3/3/1\n");
  Mesh mixed = parse(head + "f 1/1 2/2 3/3\nf 1 3 2\n");
  for (const Mesh* m : {&a, &b, &c, &d}) EXPECT_EQ(m->F.row(0), Eigen::RowVector3i(0, 1, 2));
  EXPECT_FALSE(a.has_uv());
  EXPECT_TRUE(b.has_uv());
  EXPECT_FALSE(c.has_uv());
  EXPECT_TRUE(d.has_uv());
  EXPECT_EQ(d.FUV.row(0), Eigen::RowVector3i(0, 1, 2));
  EXPECT_EQ(d.UV.row(2), Eigen::RowVector2f(0, 1));
  EXPECT_FALSE(mixed.has_uv());
}

TEST(ioObj, CommentsBlankLinesCrlfAndIgnoredStatements) {
  Mesh m = parse("# a comment\r\nmtllib a.mtl\r\n\r\n  v 0 0 0 # trailing\r\nv +1 0 0\r\nv 0 1e0 0\r\n"
                 "usemtl skin\r\ns 1\r\nvp 0.5\r\nl 1 2\r\nf 1 2 3 # done\r\n");
  EXPECT_EQ(m.num_vertices(), 3);
  EXPECT_EQ(m.num_faces(), 1);
  EXPECT_EQ(m.V(1, 0), 1.0f);
}

// A quad, a triangle and a pentagon with UVs and colours: write_obj -> read_obj gives the same
// mesh, polygons included, floats bit for bit.
TEST(ioObj, WriteReadRoundTripKeepsPolygonsUvsAndColours) {
  Mesh m = parse("v 0.1 0 0 0.5 0.25 1\nv 1 0 0 0 0 0\nv 1 1 1e-7 1 1 1\nv 0 1 0 0.3 0.3 0.3\nv 2 0 0 0 1 0\n"
                 "v 2 1 0 1 0 0\nv 1.5 2 0 0 0 1\n"
                 "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\n"
                 "f 1/1 2/2 3/3 4/4\nf 2/2 5/5 6/1\nf 3/3 2/1 6/2 7/3 4/4\n");
  const auto dir = testing::temp_dir("obj_round_trip");
  ASSERT_TRUE(io::write_obj(m, dir / "m.obj").ok());
  auto back = io::read_obj(dir / "m.obj");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->V, m.V);
  EXPECT_EQ(back->F, m.F);
  EXPECT_EQ(back->C, m.C);
  EXPECT_EQ(back->UV, m.UV);
  EXPECT_EQ(back->FUV, m.FUV);
  EXPECT_EQ(back->polygon_sizes, (std::vector<int32_t>{4, 3, 5}));
  EXPECT_EQ(back->face_polygon, m.face_polygon);
}

// A mesh whose triangles were edited since it was read is written as triangles, not as
// polygons that no longer exist.
TEST(ioObj, EditedTrianglesAreWrittenAsTriangles) {
  Mesh m = parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
  m.F.row(1) = Eigen::RowVector3i(3, 0, 2);  // same triangle, rotated: no longer the fan of the quad
  const std::string text = io::format_obj(m);
  EXPECT_NE(text.find("f 1 2 3\n"), std::string::npos) << text;
  EXPECT_NE(text.find("f 4 1 3\n"), std::string::npos) << text;
}

TEST(ioObj, PositionsOnlyReaderMatchesTheFullReader) {
  const auto path = data_path("jeeliz-boy/morph_3.obj");
  auto full = io::read_obj(path);
  auto pos = io::read_obj_positions(path);
  ASSERT_TRUE(full.ok()) << full.status().message();
  ASSERT_TRUE(pos.ok()) << pos.status().message();
  EXPECT_EQ(*pos, full->V);
}

struct SharedMesh {
  const char* path;
  int64_t vertices, polygons;
};

// The counts of the data README (vertices / faces, faces = the file's polygons).
TEST(ioObj, SharedMeshesLoadWithTheReadmeCounts) {
  const SharedMesh meshes[] = {{"ict-facekit/generic_neutral_mesh.obj", 26719, 26384},
                               {"jeeliz-boy/base.obj", 13087, 21094},
                               {"jeeliz-fox/base.obj", 9157, 9028},
                               {"mediapipe/canonical_face_model.obj", 468, 898},
                               {"lee-perry-smith/LeePerrySmith.obj", 8838, 8839}};
  for (const auto& s : meshes) {
    const auto t0 = std::chrono::steady_clock::now();
    auto m = io::read_obj(data_path(s.path));
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_TRUE(m.ok()) << m.status().message();
    EXPECT_EQ(m->num_vertices(), s.vertices) << s.path;
    EXPECT_EQ(static_cast<int64_t>(m->polygon_sizes.size()), s.polygons) << s.path;
    int64_t triangles = 0;
    for (int32_t n : m->polygon_sizes) triangles += n - 2;
    EXPECT_EQ(m->num_faces(), triangles) << s.path;
    EXPECT_TRUE(m->has_uv()) << s.path;  // all five carry texture coordinates
    EXPECT_TRUE(validate_mesh(*m, s.path).ok());
    std::printf("[ioObj] %-40s %6lld vertices %6lld polygons %6lld triangles  %.1f ms\n", s.path,
                static_cast<long long>(m->num_vertices()), static_cast<long long>(m->polygon_sizes.size()),
                static_cast<long long>(m->num_faces()), ms);
  }
}

// ICT FaceKit: 548 triangles and 25,836 quads (the two concave quads of DESIGN §6 among them).
TEST(ioObj, IctNeutralKeepsItsQuads) {
  auto m = io::read_obj(data_path("ict-facekit/generic_neutral_mesh.obj"));
  ASSERT_TRUE(m.ok()) << m.status().message();
  int64_t quads = std::count(m->polygon_sizes.begin(), m->polygon_sizes.end(), 4);
  EXPECT_EQ(quads, 25836);
  EXPECT_EQ(m->num_faces(), 548 + 2 * 25836);
}

}  // namespace
}  // namespace facexfer
