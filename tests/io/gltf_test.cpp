// glTF/GLB: round trips of a hand-made rig, sparse targets, UV seams, and files written by
// others (non-indexed, small index types, sparse targets, names in extras).
#include <gtest/gtest.h>

#include <cstring>
#include <nlohmann/json.hpp>

#include "host/core/file_util.h"
#include "host/io/gltf.h"
#include "host/io/obj.h"
#include "host/io/rig.h"
#include "tests/common/test_data.h"
#include "tests/io/io_test_util.h"

namespace facexfer {
namespace {

//   6---7---8      a 3 x 3 grid, four quads. UVs: the left column of quads maps to the left
//   | 2 | 3 |      half of the texture, the right column to a separate island, so vertices
//   3---4---5      1, 4 and 7 (the middle column) sit on a UV seam and need one glTF vertex per
//   | 0 | 1 |      island: 9 mesh vertices, 12 glTF vertices.
//   0---1---2
Rig make_grid_rig() {
  Rig r;
  Mesh& m = r.neutral;
  m.V.resize(9, 3);
  for (int i = 0; i < 9; ++i) m.V.row(i) = Eigen::RowVector3f(float(i % 3), float(i / 3), 0.1f * float(i));
  const int quads[4][4] = {{0, 1, 4, 3}, {1, 2, 5, 4}, {3, 4, 7, 6}, {4, 5, 8, 7}};
  m.F.resize(8, 3);
  m.FUV.resize(8, 3);
  m.UV.resize(12, 2);
  // UV rows 0..5: left island (x in 0..0.4), rows 6..11: right island (x in 0.6..1).
  for (int i = 0; i < 6; ++i) {
    m.UV.row(i) = Eigen::RowVector2f(0.2f * float(i % 2), 0.5f * float(i / 2));
    m.UV.row(6 + i) = Eigen::RowVector2f(0.6f + 0.2f * float(i % 2), 0.5f * float(i / 2));
  }
  for (int q = 0; q < 4; ++q) {
    int uvq[4];
    for (int c = 0; c < 4; ++c) {
      const int v = quads[q][c], col = v % 3, row = v / 3;
      const bool right = q % 2 == 1;
      uvq[c] = (right ? 6 : 0) + row * 2 + (col - (right ? 1 : 0));
    }
    m.F.row(2 * q) = Eigen::RowVector3i(quads[q][0], quads[q][1], quads[q][2]);
    m.F.row(2 * q + 1) = Eigen::RowVector3i(quads[q][0], quads[q][2], quads[q][3]);
    m.FUV.row(2 * q) = Eigen::RowVector3i(uvq[0], uvq[1], uvq[2]);
    m.FUV.row(2 * q + 1) = Eigen::RowVector3i(uvq[0], uvq[2], uvq[3]);
    m.face_polygon.insert(m.face_polygon.end(), {q, q});
    m.polygon_sizes.push_back(4);
  }
  m.C.resize(9, 3);
  for (int i = 0; i < 9; ++i) m.C.row(i) = Eigen::RowVector3f(float(i) / 8.0f, 0.5f, 1.0f - float(i) / 8.0f);

  r.names = {"one", "all", "none"};
  MatrixX3f one = MatrixX3f::Zero(9, 3), all(9, 3), none = MatrixX3f::Zero(9, 3);
  one.row(4) = Eigen::RowVector3f(0, 0, 0.25f);
  for (int i = 0; i < 9; ++i) all.row(i) = Eigen::RowVector3f(0.01f * float(i), -0.02f, 0.003f * float(i * i));
  r.deltas = {one, all, none};

  r.landmarks.points.resize(kNumLandmarks);
  for (int i = 0; i < kNumLandmarks; ++i) {
    SurfacePoint& p = r.landmarks.points[static_cast<size_t>(i)];
    if (i % 2 == 0) {
      p.vertex = i % 9;
    } else {
      p.triangle = i % 8;
      p.bary = Eigen::Vector3f(0.2f, 0.3f, 0.5f);
    }
  }
  return r;
}

void expect_same_rig(const Rig& a, const Rig& b) {
  EXPECT_EQ(a.neutral.V, b.neutral.V);  // floats are stored as they are: bit for bit
  EXPECT_EQ(a.neutral.F, b.neutral.F);
  EXPECT_EQ(a.neutral.polygon_sizes, b.neutral.polygon_sizes);
  EXPECT_EQ(a.neutral.face_polygon, b.neutral.face_polygon);
  ASSERT_EQ(a.neutral.has_uv(), b.neutral.has_uv());
  if (a.neutral.has_uv()) {  // per corner; v is flipped twice (1 - (1 - v)), hence a tolerance
    for (Eigen::Index t = 0; t < a.neutral.F.rows(); ++t)
      for (int c = 0; c < 3; ++c) {
        EXPECT_LT((a.neutral.UV.row(a.neutral.FUV(t, c)) - b.neutral.UV.row(b.neutral.FUV(t, c))).norm(), 1e-6f);
      }
  }
  EXPECT_EQ(a.neutral.C, b.neutral.C);
  EXPECT_EQ(a.names, b.names);
  ASSERT_EQ(a.deltas.size(), b.deltas.size());
  for (size_t k = 0; k < a.deltas.size(); ++k) EXPECT_LE((a.deltas[k] - b.deltas[k]).cwiseAbs().maxCoeff(), 0.0f);
  ASSERT_EQ(a.landmarks.points.size(), b.landmarks.points.size());
  for (size_t i = 0; i < a.landmarks.points.size(); ++i) {
    EXPECT_EQ(a.landmarks.points[i].vertex, b.landmarks.points[i].vertex) << i;
    EXPECT_EQ(a.landmarks.points[i].triangle, b.landmarks.points[i].triangle) << i;
    if (a.landmarks.points[i].triangle >= 0) {
      EXPECT_EQ(a.landmarks.points[i].bary, b.landmarks.points[i].bary) << i;
    }
  }
}

// The JSON of a GLB (chunk 0) or a .gltf.
nlohmann::json gltf_json(const std::string& bytes) {
  if (bytes.compare(0, 4, "glTF") != 0) return nlohmann::json::parse(bytes);
  uint32_t len = 0;
  std::memcpy(&len, bytes.data() + 12, 4);
  return nlohmann::json::parse(bytes.substr(20, len));
}

// The size of a GLB's binary chunk: what sparse accessors make smaller (the JSON grows a little).
uint32_t bin_chunk_bytes(const std::string& glb) {
  uint32_t json_len = 0, bin_len = 0;
  std::memcpy(&json_len, glb.data() + 12, 4);
  std::memcpy(&bin_len, glb.data() + 20 + json_len, 4);
  return bin_len;
}

TEST(ioGltf, GlbRoundTripKeepsUvsColoursTargetsPolygonsAndLandmarks) {
  const Rig rig = make_grid_rig();
  ASSERT_TRUE(validate_rig(rig, "grid").ok());
  const auto dir = testing::temp_dir("gltf_round_trip");
  for (const char* name : {"grid.glb", "grid.gltf"}) {
    io::GltfWriteStats stats;
    ASSERT_TRUE(io::write_gltf(rig, dir / name, {}, &stats).ok());
    EXPECT_EQ(stats.gltf_vertices, 12) << "the middle column is on a UV seam";
    auto back = io::read_gltf(dir / name);
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_EQ(back->neutral.num_vertices(), 9) << "the seam copies are merged back";
    expect_same_rig(rig, *back);
  }
}

TEST(ioGltf, SparseTargetsAreUsedWhenSmaller) {
  const Rig rig = make_grid_rig();
  io::GltfWriteStats stats;
  auto bytes = io::encode_gltf(rig, true, "grid.glb", {}, &stats);
  ASSERT_TRUE(bytes.ok()) << bytes.status().message();
  EXPECT_EQ(stats.sparse_targets, 2);  // "one" moves 1 of 12 glTF vertices, "none" nothing
  EXPECT_EQ(stats.dense_targets, 1);   // "all" moves every vertex: sparse would be larger
  const nlohmann::json j = gltf_json(*bytes);
  const auto& targets = j["meshes"][0]["primitives"][0]["targets"];
  ASSERT_EQ(targets.size(), 3u);
  const auto& one = j["accessors"][targets[0]["POSITION"].get<int>()];
  const auto& all = j["accessors"][targets[1]["POSITION"].get<int>()];
  EXPECT_TRUE(one.contains("sparse"));
  EXPECT_FALSE(one.contains("bufferView")) << "a sparse target over zeros needs no dense base";
  EXPECT_EQ(one["sparse"]["count"], 2) << "vertex 4 and its seam copy";
  EXPECT_FALSE(all.contains("sparse"));
  EXPECT_EQ(j["meshes"][0]["extras"]["targetNames"], nlohmann::json({"one", "all", "none"}));
  EXPECT_EQ(j["meshes"][0]["extras"]["facexfer"]["landmarks"].size(), 68u);
  // POSITION accessors carry min/max, as glTF requires.
  for (const auto& t : targets) {
    EXPECT_TRUE(j["accessors"][t["POSITION"].get<int>()].contains("min"));
    EXPECT_TRUE(j["accessors"][t["POSITION"].get<int>()].contains("max"));
  }

  // Dense everywhere on request, and the file reads back the same.
  io::GltfWriteStats dense_stats;
  auto dense = io::encode_gltf(rig, true, "grid.glb", {.allow_sparse = false}, &dense_stats);
  ASSERT_TRUE(dense.ok());
  EXPECT_EQ(dense_stats.sparse_targets, 0);
  EXPECT_GT(bin_chunk_bytes(*dense), bin_chunk_bytes(*bytes));
  auto back = io::decode_gltf(*dense, "dense.glb", ".");
  ASSERT_TRUE(back.ok()) << back.status().message();
  expect_same_rig(rig, *back);
}

// A real rig with its UV seams. The Jeeliz morphs were re-exported, so every vertex differs from
// the base in the last printed digit: no target is sparse, and none may lose those digits.
TEST(ioGltf, JeelizBoyGlbReadsBackExactly) {
  auto rig = io::load_rig(testing::data_path("jeeliz-boy"));
  ASSERT_TRUE(rig.ok()) << rig.status().message();
  const auto dir = testing::temp_dir("gltf_boy");
  io::GltfWriteStats stats;
  ASSERT_TRUE(io::write_gltf(*rig, dir / "boy.glb", {}, &stats).ok());
  std::printf("[ioGltf] jeeliz-boy: %lld glTF vertices for %lld, %d sparse + %d dense targets, %.2f MB\n",
              static_cast<long long>(stats.gltf_vertices), static_cast<long long>(rig->neutral.num_vertices()),
              stats.sparse_targets, stats.dense_targets, double(stats.bytes) / 1e6);
  auto back = io::read_gltf(dir / "boy.glb");
  ASSERT_TRUE(back.ok()) << back.status().message();
  expect_same_rig(*rig, *back);
}

// The Lee Perry-Smith scan has UV islands: seams split vertices, and reading back restores the
// OBJ's vertex set and quads exactly.
TEST(ioGltf, UvSeamsOfARealScanAreSplitAndMergedBack) {
  auto m = io::read_obj(testing::data_path("lee-perry-smith/LeePerrySmith.obj"));
  ASSERT_TRUE(m.ok()) << m.status().message();
  Rig rig;
  rig.neutral = *m;
  const auto dir = testing::temp_dir("gltf_lps");
  io::GltfWriteStats stats;
  ASSERT_TRUE(io::write_gltf(rig, dir / "lps.glb", {}, &stats).ok());
  EXPECT_GT(stats.gltf_vertices, m->num_vertices());
  auto back = io::read_gltf(dir / "lps.glb");
  ASSERT_TRUE(back.ok()) << back.status().message();
  expect_same_rig(rig, *back);
}

std::string base64(const std::vector<uint8_t>& b) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < b.size(); i += 3) {
    uint32_t n = uint32_t(b[i]) << 16 | (i + 1 < b.size() ? uint32_t(b[i + 1]) << 8 : 0) |
                 (i + 2 < b.size() ? uint32_t(b[i + 2]) : 0);
    out += k[n >> 18 & 63];
    out += k[n >> 12 & 63];
    out += i + 1 < b.size() ? k[n >> 6 & 63] : '=';
    out += i + 2 < b.size() ? k[n & 63] : '=';
  }
  return out;
}

template <typename T>
void append(std::vector<uint8_t>& buf, std::initializer_list<T> xs) {
  for (T x : xs) {
    uint8_t b[sizeof(T)];
    std::memcpy(b, &x, sizeof(T));
    buf.insert(buf.end(), b, b + sizeof(T));
  }
}

// Two triangles, six vertices, no "indices": the primitive is a plain triangle list.
TEST(ioGltf, ReadsANonIndexedPrimitive) {
  std::vector<uint8_t> buf;
  append<float>(buf, {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0});
  const std::string json = R"({"asset": {"version": "2.0", "generator": "hand-made"},
    "buffers": [{"byteLength": 72, "uri": "data:application/octet-stream;base64,)" + base64(buf) + R"("}],
    "bufferViews": [{"buffer": 0, "byteLength": 72}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 6, "type": "VEC3",
                   "min": [0, 0, 0], "max": [1, 1, 0]}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}]})";
  auto rig = io::decode_gltf(json, "flat.gltf", ".");
  ASSERT_TRUE(rig.ok()) << rig.status().message();
  ASSERT_EQ(rig->neutral.num_vertices(), 6);
  ASSERT_EQ(rig->neutral.num_faces(), 2);
  EXPECT_EQ(rig->neutral.F.row(0), Eigen::RowVector3i(0, 1, 2));
  EXPECT_EQ(rig->neutral.F.row(1), Eigen::RowVector3i(3, 4, 5));
  EXPECT_EQ(rig->num_shapes(), 0u);
}

// What other exporters write: uint8 indices, positions and normals interleaved in one view,
// a sparse target with uint16 indices over a dense base, a dense target, names in
// mesh.extras.targetNames, a TRIANGLE_STRIP.
//   2---3
//   | \ |   strip 0 1 2 3 = triangles (0 1 2) and (1 3 2): glTF §3.7.2.1 swaps the last two
//   0---1   corners of every odd triangle so that both stay counter-clockwise
TEST(ioGltf, ReadsThirdPartyStyleFiles) {
  std::vector<uint8_t> buf;
  // view 0: interleaved position + normal, stride 24
  const float P[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  for (const auto& p : P) append<float>(buf, {p[0], p[1], p[2], 0, 0, 1});
  // view 1 (offset 96): indices, uint8, padded to 4
  append<uint8_t>(buf, {0, 1, 2, 3});
  // view 2 (offset 100): dense base of target 0 (all 0.5 in z)
  append<float>(buf, {0, 0, .5f, 0, 0, .5f, 0, 0, .5f, 0, 0, .5f});
  // view 3 (offset 148): sparse indices uint16 {3}, padded
  append<uint16_t>(buf, {3, 0});
  // view 4 (offset 152): sparse values
  append<float>(buf, {0, 0, 2});
  // view 5 (offset 164): dense target 1
  append<float>(buf, {1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0});
  const std::string json = R"({"asset": {"version": "2.0"},
    "buffers": [{"byteLength": )" + std::to_string(buf.size()) +
                           R"(, "uri": "data:application/octet-stream;base64,)" + base64(buf) + R"("}],
    "bufferViews": [{"buffer": 0, "byteLength": 96, "byteStride": 24},
                    {"buffer": 0, "byteOffset": 96, "byteLength": 4},
                    {"buffer": 0, "byteOffset": 100, "byteLength": 48},
                    {"buffer": 0, "byteOffset": 148, "byteLength": 2},
                    {"buffer": 0, "byteOffset": 152, "byteLength": 12},
                    {"buffer": 0, "byteOffset": 164, "byteLength": 48}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
                  {"bufferView": 0, "byteOffset": 12, "componentType": 5126, "count": 4, "type": "VEC3"},
                  {"bufferView": 1, "componentType": 5121, "count": 4, "type": "SCALAR"},
                  {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0.5], "max": [0,0,2],
                   "sparse": {"count": 1, "indices": {"bufferView": 3, "componentType": 5123},
                              "values": {"bufferView": 4}}},
                  {"bufferView": 5, "componentType": 5126, "count": 4, "type": "VEC3", "min": [1,0,0], "max": [1,0,0]}],
    "meshes": [{"extras": {"targetNames": ["lift", "slide"]},
                "primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "mode": 5,
                                "targets": [{"POSITION": 3}, {"POSITION": 4}]}]}]})";
  auto rig = io::decode_gltf(json, "other.gltf", ".");
  ASSERT_TRUE(rig.ok()) << rig.status().message();
  const Mesh& m = rig->neutral;
  ASSERT_EQ(m.num_vertices(), 4);
  EXPECT_EQ(m.V.row(3), Eigen::RowVector3f(1, 1, 0));
  ASSERT_EQ(m.num_faces(), 2);
  EXPECT_EQ(m.F.row(0), Eigen::RowVector3i(0, 1, 2));
  EXPECT_EQ(m.F.row(1), Eigen::RowVector3i(1, 3, 2));
  EXPECT_EQ(rig->names, (std::vector<std::string>{"lift", "slide"}));
  EXPECT_EQ(rig->deltas[0].row(0), Eigen::RowVector3f(0, 0, 0.5f));
  EXPECT_EQ(rig->deltas[0].row(3), Eigen::RowVector3f(0, 0, 2));  // the sparse value replaced the base
  EXPECT_EQ(rig->deltas[1].row(2), Eigen::RowVector3f(1, 0, 0));
}

// A mesh of several primitives, one per material, as Blender's exporter writes a face with a
// second material: every primitive is read, one after the other (a face whose lips or eyes have
// their own material had come back as its first material's part alone). Here: primitive 0 (a
// triangle, UVs, material "skin"), primitive 1 (its own two triangles, no UVs, material "lips"),
// primitive 2 (primitive 0's vertices again, another triangle over them: shared vertices are read
// once). One morph target, lifting vertex 1 of primitive 0 and vertex 0 of primitive 1.
TEST(ioGltf, ReadsEveryPrimitiveOfTheMesh) {
  std::vector<uint8_t> buf;
  append<float>(buf, {0, 0, 0, 1, 0, 0, 0, 1, 0});                     // view 0 (0): positions A
  append<float>(buf, {0, 0, 0.5f, 1, 0, 0.75f});                       // view 1 (36): UVs A
  append<float>(buf, {0, 0, 0, 0, 0, 1, 0, 0, 0});                     // view 2 (60): target of A
  append<float>(buf, {5, 0, 0, 6, 0, 0, 5, 1, 0, 6, 1, 0});            // view 3 (96): positions B
  append<float>(buf, {0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0});            // view 4 (144): target of B
  append<uint16_t>(buf, {0, 1, 2, 1, 3, 2});                           // view 5 (192): indices B
  append<uint16_t>(buf, {0, 2, 1, 0});                                 // view 6 (204): indices C (3 + pad)
  const std::string json = R"({"asset": {"version": "2.0", "generator": "hand-made"},
    "buffers": [{"byteLength": )" + std::to_string(buf.size()) +
                           R"(, "uri": "data:application/octet-stream;base64,)" + base64(buf) + R"("}],
    "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 24},
                    {"buffer": 0, "byteOffset": 60, "byteLength": 36}, {"buffer": 0, "byteOffset": 96, "byteLength": 48},
                    {"buffer": 0, "byteOffset": 144, "byteLength": 48}, {"buffer": 0, "byteOffset": 192, "byteLength": 12},
                    {"buffer": 0, "byteOffset": 204, "byteLength": 6}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
                  {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"},
                  {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [0,0,1]},
                  {"bufferView": 3, "componentType": 5126, "count": 4, "type": "VEC3", "min": [5,0,0], "max": [6,1,0]},
                  {"bufferView": 4, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [0,0,2]},
                  {"bufferView": 5, "componentType": 5123, "count": 6, "type": "SCALAR"},
                  {"bufferView": 6, "componentType": 5123, "count": 3, "type": "SCALAR"}],
    "materials": [{"name": "skin"}, {"name": "lips"}],
    "meshes": [{"extras": {"targetNames": ["lift"]},
                "primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "material": 0, "targets": [{"POSITION": 2}]},
                               {"attributes": {"POSITION": 3}, "indices": 5, "material": 1, "targets": [{"POSITION": 4}]},
                               {"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 6, "targets": [{"POSITION": 2}]}]}]})";
  auto rig = io::decode_gltf(json, "two.gltf", ".");
  ASSERT_TRUE(rig.ok()) << rig.status().message();
  const Mesh& m = rig->neutral;
  ASSERT_EQ(m.num_vertices(), 7);  // 3 + 4: primitive 2 shares primitive 0's
  EXPECT_EQ(m.V.row(3), Eigen::RowVector3f(5, 0, 0));
  ASSERT_EQ(m.num_faces(), 4);
  EXPECT_EQ(m.F.row(0), Eigen::RowVector3i(0, 1, 2));
  EXPECT_EQ(m.F.row(1), Eigen::RowVector3i(3, 4, 5));  // primitive 1's, after primitive 0's vertices
  EXPECT_EQ(m.F.row(2), Eigen::RowVector3i(4, 6, 5));
  EXPECT_EQ(m.F.row(3), Eigen::RowVector3i(0, 2, 1));  // primitive 2 over primitive 0's vertices
  ASSERT_TRUE(m.has_uv());
  EXPECT_FLOAT_EQ(m.UV(m.FUV(0, 2), 1), 1.0f - 0.75f);
  EXPECT_EQ(m.UV.row(m.FUV(1, 0)), Eigen::RowVector2f(0, 1));  // no UVs of its own: (0, 0), v flipped
  ASSERT_EQ(rig->names, std::vector<std::string>{"lift"});
  EXPECT_EQ(rig->deltas[0].row(1), Eigen::RowVector3f(0, 0, 1));
  EXPECT_EQ(rig->deltas[0].row(3), Eigen::RowVector3f(0, 0, 2));
  EXPECT_EQ(rig->deltas[0].row(4), Eigen::RowVector3f(0, 0, 0));
  ASSERT_EQ(m.groups.size(), 3u);
  EXPECT_EQ(m.groups[0].name, "skin");
  EXPECT_EQ(m.groups[1].name, "lips");
  EXPECT_EQ(m.groups[1].vertices, (std::vector<int32_t>{3, 4, 5, 6}));
  EXPECT_EQ(m.groups[2].name, "primitive 2");

  // Primitives with different numbers of morph targets break glTF's rule: an error naming it.
  nlohmann::json j = nlohmann::json::parse(json);
  j["meshes"][0]["primitives"][1].erase("targets");
  auto bad = io::decode_gltf(j.dump(), "uneven.gltf", ".");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("uneven.gltf: mesh 0, primitive 1 has 0 morph targets"), std::string::npos)
      << bad.status().message();
}

// Several meshes, as Blender writes a head whose eyes or teeth are their own objects: every
// mesh the scene places is read at its node's world transform, morph targets matched by name
// (a mesh without one does not move under it). Node "head" holds mesh 0 (a triangle, target
// "lift"); its child "eye" holds mesh 1 (a triangle, targets "blink" and "lift") at translation
// (10, 0, 0) and scale 2; root "mirror" holds mesh 0 again at scale (-1, 1, 1).
TEST(ioGltf, ReadsEveryMeshOfTheSceneAtItsPlace) {
  std::vector<uint8_t> buf;
  append<float>(buf, {0, 0, 0, 1, 0, 0, 0, 1, 0});  // view 0 (0): positions, both meshes
  append<float>(buf, {0, 0, 0, 0, 0, 1, 0, 0, 0});  // view 1 (36): lift (vertex 1 up)
  append<float>(buf, {0, 0, 0, 0, 0, 0, 1, 0, 0});  // view 2 (72): blink (vertex 2 along x)
  const std::string json = R"({"asset": {"version": "2.0", "generator": "hand-made"},
    "buffers": [{"byteLength": 108, "uri": "data:application/octet-stream;base64,)" + base64(buf) + R"("}],
    "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 36},
                    {"buffer": 0, "byteOffset": 72, "byteLength": 36}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
                  {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [0,0,1]},
                  {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,0,0]}],
    "meshes": [{"name": "face", "extras": {"targetNames": ["lift"]},
                "primitives": [{"attributes": {"POSITION": 0}, "targets": [{"POSITION": 1}]}]},
               {"extras": {"targetNames": ["blink", "lift"]},
                "primitives": [{"attributes": {"POSITION": 0}, "targets": [{"POSITION": 2}, {"POSITION": 1}]}]}],
    "nodes": [{"name": "head", "mesh": 0, "children": [1]},
              {"name": "eye", "mesh": 1, "translation": [10, 0, 0], "scale": [2, 2, 2]},
              {"name": "mirror", "mesh": 0, "scale": [-1, 1, 1]}],
    "scenes": [{"nodes": [0, 2]}], "scene": 0})";
  auto rig = io::decode_gltf(json, "parts.gltf", ".");
  ASSERT_TRUE(rig.ok()) << rig.status().message();
  const Mesh& m = rig->neutral;
  ASSERT_EQ(m.num_vertices(), 9);
  EXPECT_EQ(m.V.row(1), Eigen::RowVector3f(1, 0, 0));   // head
  EXPECT_EQ(m.V.row(4), Eigen::RowVector3f(12, 0, 0));  // eye: 2 x (1, 0, 0) + (10, 0, 0)
  EXPECT_EQ(m.V.row(7), Eigen::RowVector3f(-1, 0, 0));  // mirror
  ASSERT_EQ(m.num_faces(), 3);
  EXPECT_EQ(m.F.row(1), Eigen::RowVector3i(3, 4, 5));
  EXPECT_EQ(m.F.row(2), Eigen::RowVector3i(6, 8, 7));  // mirrored: turned back counter-clockwise
  ASSERT_EQ(rig->names, (std::vector<std::string>{"lift", "blink"}));
  EXPECT_EQ(rig->deltas[0].row(1), Eigen::RowVector3f(0, 0, 1));
  EXPECT_EQ(rig->deltas[0].row(4), Eigen::RowVector3f(0, 0, 2));  // scaled with its node, not shifted
  EXPECT_EQ(rig->deltas[0].row(7), Eigen::RowVector3f(0, 0, 1));
  EXPECT_EQ(rig->deltas[1].row(2), Eigen::RowVector3f(0, 0, 0));  // the head has no blink
  EXPECT_EQ(rig->deltas[1].row(5), Eigen::RowVector3f(2, 0, 0));
  ASSERT_EQ(m.groups.size(), 3u);
  EXPECT_EQ(m.groups[0].name, "head");
  EXPECT_EQ(m.groups[1].name, "eye");
  EXPECT_EQ(m.groups[1].vertices, (std::vector<int32_t>{3, 4, 5}));
  EXPECT_EQ(m.groups[2].name, "mirror");

  // Chosen by node name ("eye") or mesh name ("face": both of its instances); a name that matches
  // none is an error listing the file's meshes.
  auto eye = io::decode_gltf(json, "parts.gltf", ".", {"eye"});
  ASSERT_TRUE(eye.ok()) << eye.status().message();
  ASSERT_EQ(eye->neutral.num_vertices(), 3);
  EXPECT_EQ(eye->neutral.V.row(1), Eigen::RowVector3f(12, 0, 0));
  EXPECT_EQ(eye->names, (std::vector<std::string>{"blink", "lift"}));
  auto face = io::decode_gltf(json, "parts.gltf", ".", {"face"});
  ASSERT_TRUE(face.ok()) << face.status().message();
  EXPECT_EQ(face->neutral.num_vertices(), 6);
  EXPECT_EQ(face->names, std::vector<std::string>{"lift"});
  EXPECT_TRUE(testing::error_mentions(io::decode_gltf(json, "parts.gltf", ".", {"eye", "teeth"}).status(),
                                      {"parts.gltf", "no mesh named 'teeth'", "head (mesh face), eye, mirror (mesh face)"}));
}

TEST(ioGltf, TargetsWithoutNamesAreNumberedAndDuplicatesMadeUnique) {
  Rig rig = make_grid_rig();
  auto bytes = io::encode_gltf(rig, false, "grid.gltf");
  ASSERT_TRUE(bytes.ok());
  nlohmann::json j = gltf_json(*bytes);
  j["meshes"][0]["extras"]["targetNames"] = {"same", "same", "other"};
  auto dup = io::decode_gltf(j.dump(), "dup.gltf", ".");
  ASSERT_TRUE(dup.ok()) << dup.status().message();
  EXPECT_EQ(dup->names, (std::vector<std::string>{"same", "same_2", "other"}));
  j["meshes"][0]["extras"].erase("targetNames");
  auto unnamed = io::decode_gltf(j.dump(), "unnamed.gltf", ".");
  ASSERT_TRUE(unnamed.ok()) << unnamed.status().message();
  EXPECT_EQ(unnamed->names, (std::vector<std::string>{"target_0", "target_1", "target_2"}));
}

TEST(ioGltf, AFailedWriteLeavesNothingBehind) {
  const auto dir = testing::temp_dir("gltf_atomic");
  Rig bad = make_grid_rig();
  bad.deltas[1].resize(3, 3);  // not #V rows: the rig is invalid
  EXPECT_TRUE(testing::error_mentions(io::write_gltf(bad, dir / "bad.glb"), {"bad.glb", "'all'"}));
  EXPECT_TRUE(std::filesystem::is_empty(dir)) << "neither the file nor a temporary file may be left";
  EXPECT_TRUE(testing::error_mentions(io::write_gltf(make_grid_rig(), dir / "no" / "such" / "x.glb"), {"x.glb"}));
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  // Overwriting keeps the old file until the new one is complete, then replaces it.
  ASSERT_TRUE(io::write_file_atomically(dir / "x.glb", "old").ok());
  ASSERT_TRUE(io::write_gltf(make_grid_rig(), dir / "x.glb").ok());
  EXPECT_TRUE(io::read_gltf(dir / "x.glb").ok());
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()), 1);
}

}  // namespace
}  // namespace facexfer
