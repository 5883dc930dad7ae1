// The tear fill (host/transfer/tear_fill.h): which vertices it takes, what it puts there, and that
// on the far ICT person it removes folds without adding error.
#include "host/transfer/tear_fill.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <set>

#include "host/eval/metrics.h"
#include "host/eval/protocols.h"
#include "host/transfer/transfer_rig.h"
#include "tests/common/test_data.h"
#include "tests/transfer/far_person.h"
#include "tests/transfer/assets.h"
#include "tests/transfer/test_mappings.h"

namespace facexfer {
namespace {

// An n x n grid in the z = 0 plane, unit spacing, two triangles a cell.
Mesh grid(int n) {
  Mesh m;
  m.V.resize(n * n, 3);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) m.V.row(y * n + x) << float(x), float(y), 0.0f;
  m.F.resize(2 * (n - 1) * (n - 1), 3);
  int t = 0;
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      const int a = y * n + x, b = a + 1, c = a + n, d = c + 1;
      m.F.row(t++) << a, b, d;
      m.F.row(t++) << a, d, c;
    }
  return m;
}

TEST(TearFill, TakesTheTornVerticesAndFillsThemHarmonically) {
  const int n = 15;  // big enough that every edge of the centre tears (> 4x the median ratio, 1)
  const Mesh g = grid(n);
  std::vector<int32_t> to(n * n);
  for (int v = 0; v < n * n; ++v) to[v] = v;
  const int bad = 7 * n + 7;  // the centre lands on a corner of the source
  to[bad] = 0;
  Mapping m = testing::vertex_mapping(g, to);
  const int pinned = 7 * n + 9;  // two to the right: a landmark vertex, never filled
  m.landmark_target_vertex = {pinned};
  m.landmark_index = {30};
  const Csr nbr = vertex_neighbors(g.F, g.num_vertices());
  const std::vector<int32_t> torn = transfer::torn_vertices(m, g, Landmarks{}, g, nbr);
  // The centre's edges tear; with one ring grown: every vertex within two edges of the centre.
  std::set<int32_t> want = {bad}, ring = {bad};
  for (int r = 0; r < 2; ++r) {
    std::set<int32_t> next;
    for (int32_t v : ring)
      for (int32_t k = nbr.offsets[v]; k < nbr.offsets[v + 1]; ++k) next.insert(nbr.items[k]);
    want.insert(next.begin(), next.end());
    ring = next;
  }
  want.erase(pinned);
  EXPECT_EQ(std::set<int32_t>(torn.begin(), torn.end()), want);

  // A linear field, with garbage where the mapping tore: the fill restores the linear field (the
  // mean of the neighbours of a linear field on this grid is its value) and leaves the rest alone.
  MatrixX3f linear(n * n, 3);
  for (int v = 0; v < n * n; ++v) linear.row(v) << g.V(v, 0), 2 * g.V(v, 1), 0.5f;
  std::vector<MatrixX3f> f = {linear};
  for (int32_t v : torn) f[0].row(v) << 100.0f, -50.0f, 7.0f;
  transfer::fill_torn(f, torn, nbr, 300);
  EXPECT_LT((f[0] - linear).cwiseAbs().maxCoeff(), 1e-3f);
  for (int v = 0; v < n * n; ++v)
    if (!want.count(v)) {
      ASSERT_EQ(f[0].row(v), linear.row(v)) << "vertex " << v << " is not torn and must not change";
    }
  EXPECT_TRUE(transfer::torn_vertices(testing::vertex_mapping(g, [&] {
                                        std::vector<int32_t> id(n * n);
                                        for (int v = 0; v < n * n; ++v) id[v] = v;
                                        return id;
                                      }()),
                                      g, Landmarks{}, g, nbr)
                  .empty())
      << "an untorn mapping fills nothing";
}

// On the far ICT person (face-only remesh, ~5k vertices), the shapes with most folds: fewer
// flipped triangles with the fill, and no more error against the truth.
TEST(TearFill, RemovesFoldsOnTheFarPersonWithoutAddingError) {
  const Rig& ict = testing::shared_rig("ict-facekit");
  auto target = testing::far_person(5000, false);
  ASSERT_TRUE(target.ok()) << target.status().message();
  Rig t;
  t.neutral = target->rig.neutral;
  t.landmarks = target->rig.landmarks;
  transfer::TransferOptions on;
  on.shapes = {"jawOpen", "mouthLeft", "mouthSmile_L", "cheekPuff_L", "browInnerUp_L"};
  transfer::TransferOptions off = on;
  off.fill_tears = false;
  auto a = transfer::transfer_rig(ict, t, on, nullptr);
  ASSERT_TRUE(a.ok()) << a.status().message();
  auto b = transfer::transfer_rig(ict, t, off, nullptr, &a->mapping);
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_GT(a->torn_vertices, 0);
  EXPECT_EQ(b->torn_vertices, 0);
  int64_t flips_on = 0, flips_off = 0;
  double err_on = 0, err_off = 0;
  for (size_t i = 0; i < on.shapes.size(); ++i) {
    const auto k = std::find(ict.names.begin(), ict.names.end(), on.shapes[i]) - ict.names.begin();
    // The fixture's truth: the ICT deltas sampled at each vertex's true place (unscaled).
    const MatrixX3f truth = eval::sample_field(ict.neutral, ict.deltas[k], target->true_triangle, target->true_bary);
    const MatrixX3f N = t.neutral.V;
    const double e_on = eval::e_disp_percent(N + a->rig.deltas[i], N + truth, N);
    const double e_off = eval::e_disp_percent(N + b->rig.deltas[i], N + truth, N);
    std::printf("%s: flipped %lld with the fill, %lld without; e_disp %.2f / %.2f %%\n", on.shapes[i].c_str(),
                (long long)a->quality[i].flipped_triangles, (long long)b->quality[i].flipped_triangles, e_on, e_off);
    flips_on += a->quality[i].flipped_triangles;
    flips_off += b->quality[i].flipped_triangles;
    err_on += e_on;
    err_off += e_off;
  }
  std::printf("torn vertices %lld of %lld; flips %lld -> %lld; mean e_disp %.3f -> %.3f %%\n",
              (long long)a->torn_vertices, (long long)t.neutral.num_vertices(), (long long)flips_off,
              (long long)flips_on, err_off / on.shapes.size(), err_on / on.shapes.size());
  EXPECT_LT(flips_on, flips_off);
  EXPECT_LE(err_on, err_off + 1e-6 * on.shapes.size());
}

}  // namespace
}  // namespace facexfer
