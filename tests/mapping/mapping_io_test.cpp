// The mapping file: round trip, and the errors for a damaged or mismatched file.
#include "host/mapping/mapping_io.h"

#include <gtest/gtest.h>

#include <fstream>

#include "tests/common/test_data.h"

namespace facexfer::testing {
namespace {

Mapping small_mapping() {
  Mapping m;
  m.num_source_vertices = 10;
  m.num_source_triangles = 7;
  m.num_target_vertices = 3;
  m.source_topology_hash = 0x1234;
  m.target_topology_hash = 0xabcd;
  m.region = {0, 5, 2};
  m.source_triangle = {6, 0, 3};
  m.bary.resize(3, 3);
  m.bary << 1, 0, 0, 0.25f, 0.5f, 0.25f, 0.1f, 0.2f, 0.7f;
  m.offset = {0.5f, -0.25f, 0};
  m.region_maps.assign(6, Eigen::Matrix3f::Identity());
  m.region_maps[5](0, 1) = 2.5f;
  m.landmark_target_vertex = {2};
  m.landmark_index = {30};
  m.source_landmarks.points.resize(kNumLandmarks);
  m.source_landmarks.points[3].vertex = 4;
  m.source_landmarks.points[4].triangle = 2;
  m.source_landmarks.points[4].bary = {0.2f, 0.3f, 0.5f};
  return m;
}

TEST(MappingIo, RoundTrip) {
  const auto path = temp_dir("mapping_io") / "m.fxmap";
  const Mapping m = small_mapping();
  ASSERT_TRUE(mapping::write_mapping(m, path).ok());
  auto r = mapping::read_mapping(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->num_source_vertices, 10);
  EXPECT_EQ(r->num_source_triangles, 7);
  EXPECT_EQ(r->target_topology_hash, 0xabcdu);
  EXPECT_EQ(r->region, m.region);
  EXPECT_EQ(r->source_triangle, m.source_triangle);
  EXPECT_EQ(r->bary, m.bary);
  EXPECT_EQ(r->offset, m.offset);
  ASSERT_EQ(r->region_maps.size(), 6u);
  EXPECT_EQ(r->region_maps[5], m.region_maps[5]);
  EXPECT_EQ(r->landmark_index, m.landmark_index);
  EXPECT_EQ(r->source_landmarks.points[4].triangle, 2);
  EXPECT_EQ(r->source_landmarks.points[4].bary, m.source_landmarks.points[4].bary);
  EXPECT_EQ(r->source_landmarks.points[3].vertex, 4);
}

TEST(MappingIo, DamagedFilesAreErrors) {
  const auto dir = temp_dir("mapping_io_bad");
  ASSERT_TRUE(mapping::write_mapping(small_mapping(), dir / "m.fxmap").ok());
  std::ifstream in(dir / "m.fxmap", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  auto write = [&](const std::string& name, const std::string& b) {
    std::ofstream(dir / name, std::ios::binary) << b;
    return dir / name;
  };
  auto truncated = mapping::read_mapping(write("short.fxmap", bytes.substr(0, bytes.size() - 20)));
  EXPECT_FALSE(truncated.ok());
  std::string flipped = bytes;
  flipped[60] ^= 1;
  auto damaged = mapping::read_mapping(write("flip.fxmap", flipped));
  ASSERT_FALSE(damaged.ok());
  EXPECT_NE(damaged.status().message().find("checksum"), std::string::npos) << damaged.status().message();
  auto other = mapping::read_mapping(write("obj.fxmap", "v 0 0 0\n"));
  ASSERT_FALSE(other.ok());
  EXPECT_NE(other.status().message().find("magic"), std::string::npos);
  Mapping bad = small_mapping();
  bad.offset.pop_back();
  EXPECT_FALSE(mapping::write_mapping(bad, dir / "bad.fxmap").ok());
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.fxmap"));
}

TEST(MappingIo, DetectsAMismatchedTarget) {
  Mesh a;
  a.V = MatrixX3f::Zero(4, 3);
  a.F.resize(2, 3);
  a.F << 0, 1, 2, 0, 2, 3;
  Mesh b = a;
  b.F << 0, 1, 2, 0, 3, 2;
  Mapping m;
  m.num_source_vertices = 4;
  m.num_source_triangles = 2;
  m.num_target_vertices = 4;
  m.source_topology_hash = mapping::topology_hash(a);
  m.target_topology_hash = mapping::topology_hash(a);
  EXPECT_TRUE(mapping::check_mapping_matches(m, a, a).ok());
  const Status s = mapping::check_mapping_matches(m, a, b);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("target"), std::string::npos);
}

}  // namespace
}  // namespace facexfer::testing
