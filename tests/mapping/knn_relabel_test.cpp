// KNN relabel: the pass rule (k, majority, ties), the nearest-point fallback, and GPU == CPU.
#include "cpu_reference/knn_relabel.h"

#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "cpu_reference/classify.h"
#include "host/mapping/canonical.h"
#include "host/mapping/face_template.h"
#include "kernels/knn_relabel.h"
#include "tests/common/vk_fixture.h"
#include "tests/mapping/mapping_fixture.h"

namespace facexfer::testing {
namespace {

// A fan: vertex 0 in the middle, 1..4 around it (triangles 0-1-2, 0-2-3, 0-3-4), and a separate
// triangle 5-6-7 far away (a part no label reaches through edges).
Mesh fan_and_island() {
  Mesh m;
  m.V.resize(8, 3);
  m.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, -1, 0, 0, 0, -1, 0, 10, 0, 0, 11, 0, 0, 10, 1, 0;
  m.F.resize(4, 3);
  m.F << 0, 1, 2, 0, 2, 3, 0, 3, 4, 5, 6, 7;
  return m;
}

TEST(KnnRelabel, MajorityAndTieRule) {
  const Mesh m = fan_and_island();
  const Csr nbr = vertex_neighbors(m.F, m.V.rows());
  // Vertex 0's neighbours 1..4 hold 7, 3, 3, 7: a tie between 3 and 7 -> 3.
  std::vector<int32_t> in = {-1, 7, 3, 3, 7, -1, -1, -1}, out;
  EXPECT_EQ(ref::knn_relabel_pass(in, out, nbr, 2), 1);
  EXPECT_EQ(out[0], 3);
  in = {-1, 7, 3, 7, 7, -1, -1, -1};
  ref::knn_relabel_pass(in, out, nbr, 2);
  EXPECT_EQ(out[0], 7);
}

TEST(KnnRelabel, WaitsForKNeighbours) {
  const Mesh m = fan_and_island();
  const Csr nbr = vertex_neighbors(m.F, m.V.rows());
  // Vertex 0 has 4 neighbours, one labelled: k = 2 waits, k = 1 takes it.
  std::vector<int32_t> in = {-1, 5, -1, -1, -1, -1, -1, -1}, out;
  EXPECT_EQ(ref::knn_relabel_pass(in, out, nbr, 2), 0);  // vertices 0 and 2 see 1 labelled neighbour
  EXPECT_EQ(out[0], -1);
  EXPECT_EQ(ref::knn_relabel_pass(in, out, nbr, 1), 2);
  EXPECT_EQ(out[0], 5);
  EXPECT_EQ(out[2], 5);
}

// The passes fill the fan; the island has no labelled neighbour and takes the label of the
// nearest labelled vertex in 3D (vertex 1 at x = 1 is nearest to x = 10).
TEST(KnnRelabel, DisconnectedPartTakesNearestLabel) {
  const Mesh m = fan_and_island();
  const Csr nbr = vertex_neighbors(m.F, m.V.rows());
  std::vector<int32_t> labels = {-1, 4, 2, -1, -1, -1, -1, -1};
  const ref::KnnRelabelStats st = ref::knn_relabel(labels, nbr, m.V, 2);
  EXPECT_EQ(labels, (std::vector<int32_t>{2, 4, 2, 2, 2, 4, 4, 4}));
  EXPECT_EQ(st.by_neighbors, 3);
  EXPECT_EQ(st.by_nearest, 3);
  EXPECT_GE(st.passes, 2);
}

// label_by_nearest against brute force (nearest labelled vertex, ties: the lowest id): labelled
// points on a face-sized sheet, unlabelled ones on it, beside it and far behind it (a scalp's
// points, whose shells reach across the grid), and exact ties on a lattice.
TEST(KnnRelabel, NearestLabelIsTheBruteForceNearest) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  MatrixX3f V(3000, 3);
  std::vector<int32_t> labels(3000, -1);
  for (int i = 0; i < 3000; ++i) {
    if (i < 1500) {  // the labelled sheet, z = 0
      V.row(i) << u(rng) * 10, u(rng) * 12, 0.05f * u(rng);
      labels[size_t(i)] = i % 97;
    } else if (i < 2000) {  // on the sheet
      V.row(i) << u(rng) * 10, u(rng) * 12, 0.05f * u(rng);
    } else if (i < 2600) {  // far behind and around it
      V.row(i) << -15 + u(rng) * 40, -15 + u(rng) * 42, -30 + u(rng) * 20;
    } else {  // a lattice of labelled and unlabelled points: equal distances
      const int k = i - 2600;
      V.row(i) << 20 + float(k % 20), float(k / 20), 0;
      if (k % 2 == 0) labels[size_t(i)] = 100 + k;
    }
  }
  std::vector<int32_t> want = labels;
  for (int v = 0; v < 3000; ++v) {
    if (labels[size_t(v)] >= 0) continue;
    float best = std::numeric_limits<float>::infinity();
    int best_u = -1;
    for (int w = 0; w < 3000; ++w) {
      if (labels[size_t(w)] < 0) continue;
      const float d = (V.row(w) - V.row(v)).squaredNorm();
      if (d < best) best = d, best_u = w;  // w ascending: the first at the least distance is the lowest id
    }
    want[size_t(v)] = labels[size_t(best_u)];
  }
  std::vector<int32_t> got = labels;
  EXPECT_EQ(ref::label_by_nearest(got, V), 1500 - 200);
  EXPECT_EQ(got, want);
}

class KnnRelabelGpuTest : public VulkanTest {};

void expect_parity(const vk::Device& device, const Mesh& mesh, const Landmarks& landmarks, const std::string& what) {
  const MatrixX3f lm = landmark_positions(mesh, landmarks);
  auto frame = mapping::canonical_frame(lm);
  ASSERT_TRUE(frame.ok());
  const MatrixX3f lc = frame->apply(lm);
  std::vector<int32_t> labels;
  MatrixX3f bary;
  ref::classify(frame->apply(mesh.V), lc.col(2).minCoeff() - 3, lc.leftCols<2>(), mapping::super_triangles(), labels,
                bary);
  const Csr nbr = vertex_neighbors(mesh.F, mesh.num_vertices());
  for (int k : {1, 2, 3}) {
    std::vector<int32_t> cpu = labels, gpu = labels;
    const ref::KnnRelabelStats sc = ref::knn_relabel(cpu, nbr, mesh.V, k);
    ref::KnnRelabelStats sg;
    Status st = kernels::knn_relabel(device, gpu, nbr, mesh.V, k, &sg);
    ASSERT_TRUE(st.ok()) << st.message();
    int64_t diff = 0, unlabelled = 0;
    for (size_t i = 0; i < cpu.size(); ++i) {
      diff += cpu[i] != gpu[i];
      unlabelled += cpu[i] < 0;
    }
    std::printf("%s k=%d: %lld by neighbours (CPU %d passes, GPU %d), %lld by nearest; labels differ at %lld\n",
                what.c_str(), k, (long long)sc.by_neighbors, sc.passes, sg.passes, (long long)sc.by_nearest,
                (long long)diff);
    EXPECT_EQ(diff, 0);
    EXPECT_EQ(unlabelled, 0);
    EXPECT_EQ(sc.by_neighbors, sg.by_neighbors);
    EXPECT_EQ(sc.by_nearest, sg.by_nearest);
    EXPECT_EQ(sc.passes, sg.passes);
    // ref::knn_relabel works on a frontier; full passes over every vertex give the same.
    std::vector<int32_t> full = labels, scratch;
    int passes = 0;
    int64_t by_passes = 0;
    for (int64_t c = 1; c != 0; ++passes) {
      c = ref::knn_relabel_pass(full, scratch, nbr, k);
      full.swap(scratch);
      by_passes += c;
    }
    ref::label_by_nearest(full, mesh.V);
    EXPECT_EQ(full, cpu) << what << " k=" << k << ": frontier and full passes";
    EXPECT_EQ(passes, sc.passes) << what;
    EXPECT_EQ(by_passes, sc.by_neighbors) << what;
  }
}

TEST_F(KnnRelabelGpuTest, MatchesCpuOnSharedMeshes) {
  for (const LandmarkedMesh& m : landmarked_shared_meshes()) expect_parity(device(), m.mesh, m.landmarks, m.name);
}

}  // namespace
}  // namespace facexfer::testing
