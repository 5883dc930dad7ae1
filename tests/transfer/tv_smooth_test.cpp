// The TV smoother: neighbour lists on a hand-made mesh, GPU against the CPU reference on the
// shared meshes, the energy's fall, fixed landmarks, and what the defaults do to a real shape.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "cpu_reference/tv_smooth.h"
#include "kernels/tv_smooth.h"
#include "tests/common/vk_fixture.h"
#include "tests/transfer/assets.h"

namespace facexfer {
namespace {

using testing::shared_rig;

// GPU vs CPU after 10 iterations: sqrt and division may round differently on the device and
// the iteration carries that along; a contraction, so it stays a few ulps of the field.
constexpr double kFieldTolerance = 2e-5;   // relative to the largest displacement
constexpr double kEnergyTolerance = 2e-5;  // relative to the energy

std::vector<MatrixX3f> with_noise(const std::vector<MatrixX3f>& fields, float relative, int seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0f, 1.0f);
  std::vector<MatrixX3f> out = fields;
  for (auto& f : out) {
    const float sigma = relative * f.rowwise().norm().maxCoeff();
    for (int64_t i = 0; i < f.size(); ++i) f.data()[i] += sigma * n(rng);
  }
  return out;
}

std::vector<MatrixX3f> fields_of(const Rig& rig, size_t count) {
  std::vector<MatrixX3f> f;
  for (size_t k = 0; k < rig.num_shapes() && f.size() < count; ++k) f.push_back(rig.deltas[k]);
  for (int s = 0; f.size() < count; ++s) f.push_back(testing::synthetic_field(rig.neutral, s));
  return f;
}

std::vector<int32_t> some_vertices(int64_t n, int count) {
  std::vector<int32_t> v;
  for (int k = 0; k < count; ++k) v.push_back(static_cast<int32_t>((k * 7919) % n));
  return v;
}

// 0---1---2
// | \ | \ |
// 3---4---5
Mesh strip() {
  Mesh m;
  m.V.resize(6, 3);
  m.V << 0, 1, 0, 1, 1, 0, 2, 1, 0, 0, 0, 0, 1, 0, 0, 2, 0, 0;
  m.F.resize(4, 3);
  m.F << 0, 3, 4, 0, 4, 1, 1, 4, 5, 1, 5, 2;
  return m;
}

std::vector<std::pair<int32_t, float>> list_of(const ref::TvNeighbours& n, int v) {
  std::vector<std::pair<int32_t, float>> l;
  for (int32_t k = n.offsets[v]; k < n.offsets[v + 1]; ++k) l.emplace_back(n.items[k], n.weights[k]);
  return l;
}

TEST(TvNeighbours, RingsOnAStripAreCountedOnceAtTheirSmallestDistance) {
  ref::TvSmoothOptions o;
  o.levels = 2;
  o.sigma = 1.0f;
  const auto n = ref::tv_neighbours(strip().F, 6, o);
  const float w1 = std::exp(-0.5f), w2 = std::exp(-2.0f);
  using L = std::vector<std::pair<int32_t, float>>;
  EXPECT_EQ(list_of(n, 2), (L{{1, w1}, {5, w1}, {0, w2}, {4, w2}}));  // 3 is three rings away
  EXPECT_EQ(list_of(n, 0), (L{{1, w1}, {3, w1}, {4, w1}, {2, w2}, {5, w2}}));
  EXPECT_EQ(list_of(n, 4), (L{{0, w1}, {1, w1}, {3, w1}, {5, w1}, {2, w2}}));
}

TEST(TvNeighbours, TheCapKeepsTheNearestAndTheListsSymmetric) {
  ref::TvSmoothOptions o;
  o.levels = 2;
  o.max_neighbours = 2;
  const auto n = ref::tv_neighbours(strip().F, 6, o);
  for (int v = 0; v < 6; ++v) {
    const auto l = list_of(n, v);
    EXPECT_LE(l.size(), 2u) << v;
    for (const auto& [j, w] : l) {
      const auto back = list_of(n, j);
      EXPECT_TRUE(std::any_of(back.begin(), back.end(), [&](const auto& e) { return e.first == v; }))
          << v << " lists " << j << " but not the reverse";
    }
  }
  // Vertex 4 keeps 0 and 1 (lowest ids of ring 1); 0 keeps 1 and 3, so (4, 0) is dropped, (4, 1)
  // too (1 keeps 0 and 2): 4 ends with no neighbours.
  EXPECT_TRUE(list_of(n, 4).empty());
  const float w1 = std::exp(-0.5f);
  EXPECT_EQ(list_of(n, 0), (std::vector<std::pair<int32_t, float>>{{1, w1}, {3, w1}}));
}

TEST(TvOptions, BadOptionsAreErrorsNamingTheOption) {
  ref::TvSmoothOptions o;
  o.levels = 0;
  EXPECT_NE(ref::validate_tv_options(o).message().find("levels"), std::string::npos);
  o = {};
  o.eps = 0;
  EXPECT_NE(ref::validate_tv_options(o).message().find("eps"), std::string::npos);
  o = {};
  o.lambda = -1;
  EXPECT_NE(ref::validate_tv_options(o).message().find("lambda"), std::string::npos);
  o = {};
  o.sigma = std::nanf("");
  EXPECT_FALSE(ref::validate_tv_options(o).ok());
  EXPECT_TRUE(ref::validate_tv_options({}).ok());
  EXPECT_FALSE(ref::TvSmoother::create(strip(), {6}, {}).ok()) << "a fixed vertex outside the mesh";
}

class TvSmoothTest : public testing::VulkanTest {};

TEST_F(TvSmoothTest, GpuMatchesCpuReferenceOnEverySharedMesh) {
  const std::vector<std::string> rigs = {"ict-facekit", "jeeliz-boy", "jeeliz-fox", "mediapipe/canonical_face_model.obj",
                                         "lee-perry-smith/LeePerrySmith.obj"};
  ref::TvSmoothOptions o;
  o.lambda = 0.05f;  // stronger than the default so that the fields move well away from d0
  // 3 fields: the shader's one-field-per-invocation path; 6: its vec4 path, padded to 8 with zero
  // fields (kernels/tv_smooth.h). Few fields keep the CPU reference's time down on ICT.
  for (const size_t count : {size_t{3}, size_t{6}})
  for (const std::string& name : rigs) {
    const Rig& rig = shared_rig(name);
    const auto d0 = with_noise(fields_of(rig, count), 0.02f, 11);
    const auto fixed = some_vertices(rig.neutral.num_vertices(), 20);
    auto cpu = ref::TvSmoother::create(rig.neutral, fixed, o);
    ASSERT_TRUE(cpu.ok()) << cpu.status().message();
    auto gpu = kernels::TvSmoother::create(device(), rig.neutral, fixed, o);
    ASSERT_TRUE(gpu.ok()) << gpu.status().message();
    ASSERT_TRUE(cpu->set_fields(d0).ok());
    ASSERT_TRUE(gpu->set_fields(d0).ok());
    cpu->run(10);
    ASSERT_TRUE(gpu->run(4).ok());
    ASSERT_TRUE(gpu->run(6).ok());  // run() resumes where it stopped
    auto g = gpu->fields();
    ASSERT_TRUE(g.ok());
    const auto e = testing::field_error(*g, cpu->fields());
    const auto moved = testing::field_error(cpu->fields(), d0);
    auto ge = gpu->energy();
    ASSERT_TRUE(ge.ok());
    const auto ce = cpu->energy();
    double energy_err = 0;
    for (size_t s = 0; s < ce.size(); ++s) energy_err = std::max(energy_err, std::abs((*ge)[s] - ce[s]) / ce[s]);
    std::cerr << name << " (" << rig.neutral.num_vertices() << " vertices, " << count
              << " fields): fields GPU vs CPU max " << e.max
              << " mean " << e.mean << " (largest " << e.scale << ", moved by up to " << moved.max
              << "); energy relative error " << energy_err << "\n";
    EXPECT_LE(e.max, kFieldTolerance * e.scale) << name;
    EXPECT_LE(energy_err, kEnergyTolerance) << name;
    EXPECT_GT(moved.max, 100 * e.max) << name << ": the fields must have moved for the comparison to mean much";
    for (int32_t v : fixed)
      for (size_t s = 0; s < d0.size(); ++s) ASSERT_EQ((*g)[s].row(v), d0[s].row(v)) << "fixed vertex " << v;
  }
}

// The AVX-512 blocks against the plain loops, bit for bit, on ICT FaceKit's neutral: field
// counts below, at and across the block of 16 (a masked last block), a zero field (the keep
// select) and fixed vertices, three iterations from a noisy start so that every neighbour term
// is non-trivial. Where the CPU has no AVX-512 both calls run the plain loops (said on stderr).
TEST(TvIterate, BlockedLoopsGiveThePlainLoopsBits) {
  const Rig& ict = shared_rig("ict-facekit");
  const int64_t nv = ict.neutral.num_vertices();
  ref::TvSmoothOptions o;
  o.lambda = 0.05f;
  const ref::TvNeighbours nbrs = ref::tv_neighbours(ict.neutral.F, nv, o);
  std::vector<uint8_t> fixed(static_cast<size_t>(nv), 0);
  for (int32_t v : some_vertices(nv, 40)) fixed[static_cast<size_t>(v)] = 1;
  std::cerr << "blocked loops on this CPU: " << (ref::tv_blocked_loops_available() ? "AVX-512" : "none (plain twice)")
            << "\n";
  for (const size_t count : {size_t{1}, size_t{3}, size_t{16}, size_t{21}, size_t{57}}) {
    std::vector<MatrixX3f> d0 = with_noise(fields_of(ict, count), 0.05f, 5);
    if (count > 2) d0[1].setZero();
    const auto params = ref::tv_field_params(d0, o);
    const std::vector<float> p0 = ref::pack_fields(d0);
    std::vector<float> plain = p0, fast = p0, scratch;
    for (int k = 0; k < 3; ++k) {
      ref::tv_iterate_packed(nbrs, fixed, params, p0, plain, scratch, ref::TvLoops::kPlain);
      std::swap(plain, scratch);
      ref::tv_iterate_packed(nbrs, fixed, params, p0, fast, scratch, ref::TvLoops::kFastest);
      std::swap(fast, scratch);
    }
    ASSERT_EQ(plain.size(), fast.size());
    size_t differ = 0;
    for (size_t i = 0; i < plain.size(); ++i) differ += std::memcmp(&plain[i], &fast[i], sizeof(float)) != 0;
    EXPECT_EQ(differ, 0u) << count << " fields: " << differ << " of " << plain.size() << " floats differ";
    EXPECT_NE(plain, p0) << count << " fields: the iteration must have moved the fields";
    // The energy's loops likewise, on the moved fields (a term off by one bit shows in the sum).
    const std::vector<double> e_plain = ref::tv_energy_packed(nbrs, params, p0, plain, ref::TvLoops::kPlain);
    const std::vector<double> e_fast = ref::tv_energy_packed(nbrs, params, p0, plain, ref::TvLoops::kFastest);
    ASSERT_EQ(e_plain.size(), count);
    for (size_t s = 0; s < count; ++s)
      EXPECT_EQ(std::memcmp(&e_plain[s], &e_fast[s], sizeof(double)), 0)
          << count << " fields, field " << s << ": energy " << e_plain[s] << " (plain) vs " << e_fast[s];
  }
}

// Each field is smoothed on its own: 21 fields (a zero one among them) at once, and the same in
// parts of 16 and 5 and of 1 and 20, give the same bits, fields and energies.
// The transfer stage relies on it to smooth in batches (host/transfer/transfer_rig.cpp).
TEST(TvSmoother, FieldsAreSmoothedIndependently) {
  const Rig& ict = shared_rig("ict-facekit");
  std::vector<MatrixX3f> d0 = with_noise(fields_of(ict, 21), 0.05f, 9);
  d0[4].setZero();
  auto s = ref::TvSmoother::create(ict.neutral, some_vertices(ict.neutral.num_vertices(), 40));
  ASSERT_TRUE(s.ok()) << s.status().message();
  auto smooth = [&](const std::vector<MatrixX3f>& f, std::vector<double>* energy) {
    EXPECT_TRUE(s->set_fields(f).ok());
    s->run(4);
    *energy = s->energy();
    return s->fields();
  };
  std::vector<double> e_all;
  const std::vector<MatrixX3f> all = smooth(d0, &e_all);
  for (const size_t cut : {size_t{16}, size_t{1}}) {
    std::vector<double> e_a, e_b;
    std::vector<MatrixX3f> a = smooth({d0.begin(), d0.begin() + long(cut)}, &e_a);
    const std::vector<MatrixX3f> b = smooth({d0.begin() + long(cut), d0.end()}, &e_b);
    a.insert(a.end(), b.begin(), b.end());
    e_a.insert(e_a.end(), e_b.begin(), e_b.end());
    ASSERT_EQ(a.size(), all.size());
    for (size_t k = 0; k < all.size(); ++k) {
      EXPECT_EQ(std::memcmp(a[k].data(), all[k].data(), sizeof(float) * size_t(all[k].size())), 0)
          << "field " << k << " differs when cut at " << cut;
      EXPECT_EQ(e_a[k], e_all[k]) << "energy of field " << k << " when cut at " << cut;
    }
  }
  EXPECT_NE(all[0], d0[0]) << "the smoothing must have moved the fields";
}

void expect_monotone(const std::vector<std::vector<double>>& curve, const std::string& what) {
  for (size_t s = 0; s < curve[0].size(); ++s) {
    std::cerr << what << " field " << s << " energy:";
    for (const auto& e : curve) std::cerr << " " << e[s];
    std::cerr << "\n";
    for (size_t k = 1; k < curve.size(); ++k)
      EXPECT_LE(curve[k][s], curve[k - 1][s] * (1 + 1e-6)) << what << " field " << s << " rose at iteration " << k;
    EXPECT_LT(curve.back()[s], 0.9 * curve[0][s]) << what << " field " << s << " barely fell";
  }
}

TEST_F(TvSmoothTest, EnergyFallsAtEveryIteration) {
  const Rig& ict = shared_rig("ict-facekit");
  const Rig& lps = shared_rig("lee-perry-smith/LeePerrySmith.obj");
  const auto jaw = std::find(ict.names.begin(), ict.names.end(), "jawOpen") - ict.names.begin();
  const std::vector<MatrixX3f> ict_fields = with_noise({ict.deltas[jaw]}, 0.05f, 3);
  const std::vector<MatrixX3f> lps_fields = with_noise(fields_of(lps, 2), 0.05f, 4);
  ref::TvSmoothOptions o;
  o.lambda = 0.01f;  // the strong setting, so that the curve has somewhere to go
  {
    auto s = ref::TvSmoother::create(lps.neutral, some_vertices(lps.neutral.num_vertices(), 68), o);
    ASSERT_TRUE(s.ok() && s->set_fields(lps_fields).ok());
    std::vector<std::vector<double>> curve{s->energy()};
    for (int k = 0; k < 15; ++k) {
      s->run(1);
      curve.push_back(s->energy());
    }
    expect_monotone(curve, "CPU Lee Perry-Smith");
  }
  for (const auto* rig : {&ict, &lps}) {
    auto s = kernels::TvSmoother::create(device(), rig->neutral, some_vertices(rig->neutral.num_vertices(), 68), o);
    ASSERT_TRUE(s.ok() && s->set_fields(rig == &ict ? ict_fields : lps_fields).ok());
    std::vector<std::vector<double>> curve;
    for (int k = 0; k <= 15; ++k) {
      if (k) {
        ASSERT_TRUE(s->run(1).ok());
      }
      auto e = s->energy();
      ASSERT_TRUE(e.ok());
      curve.push_back(*e);
    }
    expect_monotone(curve, rig == &ict ? "GPU ICT jawOpen" : "GPU Lee Perry-Smith");
  }
}

// What the smoothing does to a real expression with 2 % noise added, at the defaults (the
// target's detail first: the clean shape barely changes, the noise drops by a fifth or more) and
// at a strong setting (lambda 0.01: the noise drops by a third to two thirds, the clean shape
// changes by a few %).
void check_noise_and_detail(const vk::Device& device, float lambda, double max_noise_ratio, double max_e_disp) {
  const Rig& ict = shared_rig("ict-facekit");
  for (const std::string name : {"jawOpen", "mouthSmile_L", "eyeBlink_R"}) {
    const auto k = std::find(ict.names.begin(), ict.names.end(), name) - ict.names.begin();
    const MatrixX3f& clean = ict.deltas[k];
    const auto noisy = with_noise({clean}, 0.02f, 5)[0];
    ref::TvSmoothOptions o;
    o.lambda = lambda;
    std::vector<int32_t> fixed;
    for (const auto& p : ict.landmarks.points) fixed.push_back(p.vertex);
    auto out = kernels::tv_smooth(device, ict.neutral, fixed, {clean, noisy}, o);
    ASSERT_TRUE(out.ok()) << out.status().message();
    // Noise is measured where the expression moves the face (|delta| > 1 % of its largest), the
    // rest of the head being still.
    const float m = clean.rowwise().norm().maxCoeff();
    double noise_before = 0, noise_after = 0, kept_num = 0, kept_den = 0;
    for (int64_t v = 0; v < clean.rows(); ++v) {
      kept_num += ((*out)[0].row(v) - clean.row(v)).norm();
      kept_den += clean.row(v).norm();
      if (clean.row(v).norm() < 0.01f * m) continue;
      noise_before += (noisy.row(v) - clean.row(v)).squaredNorm();
      noise_after += ((*out)[1].row(v) - clean.row(v)).squaredNorm();
    }
    const double e_disp = 100 * kept_num / kept_den, ratio = std::sqrt(noise_after / noise_before);
    std::cerr << "lambda " << lambda << ", " << name << ": noise RMS after/before " << ratio
              << "; the clean shape smoothed: e_disp " << e_disp << " %\n";
    EXPECT_LT(ratio, max_noise_ratio) << name;
    EXPECT_LT(e_disp, max_e_disp) << name;
  }
}

TEST_F(TvSmoothTest, DefaultsKeepTheExpressionAndReduceNoise) {
  check_noise_and_detail(device(), ref::TvSmoothOptions{}.lambda, 0.8, 3.0);
}
TEST_F(TvSmoothTest, StrongSmoothingRemovesMoreNoise) { check_noise_and_detail(device(), 0.01f, 0.65, 10.0); }

}  // namespace
}  // namespace facexfer
