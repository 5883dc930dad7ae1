// build_mapping end to end on real meshes: identity, GPU/CPU parity.
#include "host/mapping/build_mapping.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "tests/common/vk_fixture.h"
#include "tests/mapping/mapping_fixture.h"

namespace facexfer::testing {
namespace {

using mapping::build_mapping;
using mapping::MappingOptions;
using mapping::MappingReport;

class BuildMappingTest : public VulkanTest {};

// Mapping a mesh onto itself sends every vertex to its own position (offset ~0). CPU reference.
TEST(BuildMapping, IdentityIctCpu) {
  const LandmarkedMesh& ict = ict_neutral();
  MappingReport report;
  auto m = build_mapping(ict.mesh, ict.landmarks, ict.mesh, ict.landmarks, {}, nullptr, &report);
  ASSERT_TRUE(m.ok()) << m.status().message();
  std::printf("%s", report.format(false).c_str());
  const MatrixX3f p = mapping::mapped_positions(*m, ict.mesh);
  double max_err = 0, sum = 0;
  int64_t far = 0;
  for (Eigen::Index v = 0; v < p.rows(); ++v) {
    const double e = (p.row(v) - ict.mesh.V.row(v)).norm();
    max_err = std::max(max_err, e);
    sum += e;
    far += e > 1e-3;
  }
  std::printf("identity: mean %.3g cm, max %.3g cm, %lld vertices off by > 10 um\n", sum / double(p.rows()), max_err,
              (long long)far);
  EXPECT_EQ(far, 0);
}

}  // namespace
}  // namespace facexfer::testing
