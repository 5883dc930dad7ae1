// The evaluation protocols (host/eval/protocols.h) in quick mode on the real meshes: each runs,
// and its numbers are sane in ways that could fail.
#include "host/eval/protocols.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "host/io/rig.h"
#include "tests/common/test_data.h"
#include "tests/common/vk_fixture.h"

namespace facexfer::testing {
namespace {

class ProtocolsTest : public VulkanTest {
 protected:
  eval::EvalOptions options() const {
    eval::EvalOptions o;
    o.ict_folder = data_path("ict-facekit");
    o.data_dir = data_dir();
    o.landmarks_dir = source_dir() / "tests" / "data" / "landmarks";
    o.device = &device();
    o.quick = true;
    o.log = [](const std::string& s) { std::fprintf(stderr, "%s\n", s.c_str()); };
    return o;
  }
};

// ICT FaceKit onto itself and back returns its expressions. Without smoothing the mapping and
// transfer are exact (e_disp far below 1 %, and far below doing nothing, which scores about 100 %
// or more after the alignment); with the default smoothing the double-transfer target
// (mean e_disp <= 3 %) holds on itself too.
TEST_F(ProtocolsTest, DoubleTransferOntoItselfIsNearlyExact) {
  eval::EvalOptions raw = options();
  raw.transfer.smooth = false;
  eval::EvalInputs in(raw);
  auto r = eval::run_double_transfer(in);
  ASSERT_TRUE(r.ok()) << r.status().message();
  std::printf("without smoothing:\n%s", eval::to_markdown(*r).c_str());
  ASSERT_EQ(r->targets.size(), 1u);
  ASSERT_EQ(r->expressions.size(), 2u);
  for (const eval::DoubleCell& c : r->cells) {
    EXPECT_LT(c.e_disp, 1.0) << c.expression;
    EXPECT_GT(c.e_disp_baseline, 50.0) << c.expression;
    EXPECT_LT(c.e_disp, c.e_disp_baseline / 20) << c.expression;
    EXPECT_LT(c.e3d, c.e3d_baseline) << c.expression;
    EXPECT_GT(c.e3d_baseline, 0.1) << c.expression;  // the metric's floor is not zero
    EXPECT_TRUE(std::isnan(c.e_disp_truth)) << c.expression;  // no truth for ICT FaceKit itself
    EXPECT_LT(c.e_disp_inverse, 1.0) << c.expression;         // the identity's inverse
  }
  const auto j = nlohmann::json::parse(eval::to_json(*r));
  EXPECT_EQ(j["cells"].size(), 2u);

  in.set_transfer_options(options().transfer);  // default smoothing; the mappings are reused
  auto s = eval::run_double_transfer(in);
  ASSERT_TRUE(s.ok()) << s.status().message();
  std::printf("with the default smoothing:\n%s", eval::to_markdown(*s).c_str());
  double mean = 0;
  for (const eval::DoubleCell& c : s->cells) mean += c.e_disp / double(s->cells.size());
  EXPECT_LT(mean, 3.0);
}

// The far person on another topology: its offset from the generic head is what the issue asks
// for, the transfer beats doing nothing on every shape, and the jaw shapes are found. First
// without the lid fit: the truth's blink (ICT's delta on the person's wider eye) leaves the lids
// open, and the oracle below measures the displacement map alone. Then with it (the default).
TEST_F(ProtocolsTest, GroundTruthQuick) {
  eval::EvalOptions no_fit = options();
  no_fit.transfer.fit_lids = false;
  eval::EvalInputs in(no_fit);
  auto r = eval::run_groundtruth(in);
  ASSERT_TRUE(r.ok()) << r.status().message();
  std::printf("%s", eval::to_markdown(*r).c_str());
  EXPECT_GT(r->offset_all_mm, 12.0);
  EXPECT_LT(r->offset_all_mm, 15.0);
  ASSERT_EQ(r->targets.size(), 1u);
  const eval::GroundTruthTarget& t = r->targets[0];
  EXPECT_GT(t.vertices, 3500);
  EXPECT_LT(t.vertices, 7000);
  EXPECT_GT(t.lip_vertices, 20);
  EXPECT_NE(std::find(r->jaw_shapes.begin(), r->jaw_shapes.end(), "jawOpen"), r->jaw_shapes.end());
  EXPECT_EQ(std::find(r->jaw_shapes.begin(), r->jaw_shapes.end(), "eyeBlink_L"), r->jaw_shapes.end());
  auto method = [&](const std::string& name) -> const eval::MethodErrors* {
    for (const eval::MethodErrors& m : t.methods)
      if (m.method == name) return &m;
    return nullptr;
  };
  const eval::MethodErrors* ours_p = method("facexfer");
  const eval::MethodErrors* oracle = method("facexfer, true correspondence");
  const eval::MethodErrors* nearest = method("nearest-vertex copy");
  const eval::MethodErrors* none = method("no transfer");
  ASSERT_TRUE(ours_p && oracle && nearest && none);
  const eval::MethodErrors& ours = *ours_p;
  EXPECT_NEAR(none->mean_e_disp, 100.0, 1e-3);
  // With the true correspondence what is left is the displacement map (one rotation from the
  // upper face, lengths kept): 2.1 % measured. The affine maps of the paper left 27 %.
  EXPECT_LT(oracle->mean_e_disp, 5.0);
  // The mapping's own correspondence: better than copying the nearest vertex's displacement,
  // and far better than doing nothing (13 % measured against 42 % and 100 %).
  EXPECT_LT(ours.mean_e_disp, nearest->mean_e_disp);
  EXPECT_LT(ours.mean_e_disp, 25.0);
  for (const eval::ShapeError& s : ours.shapes) {
    EXPECT_TRUE(std::isfinite(s.e_disp)) << s.shape;
    EXPECT_LT(s.e_disp, 100.0) << s.shape;
    EXPECT_GT(s.truth_max_mm, 0.1) << s.shape;
    EXPECT_LT(s.max_mm, 2 * s.truth_max_mm + 1) << s.shape;
  }
  EXPECT_FALSE(t.peer_hint.empty());  // no --peer given: says how to produce the figures

  // With the lid fit: the blink closes the lids the truth leaves open, so it costs there, but
  // stays bounded (this 5k mesh has triangles spanning the eye that no move closes; before the
  // fit's moves were capped they threw the lid 21 mm, over twice the truth's largest motion).
  in.set_transfer_options(options().transfer);
  auto f = eval::run_groundtruth(in);
  ASSERT_TRUE(f.ok()) << f.status().message();
  ASSERT_EQ(f->targets.size(), 1u);
  const eval::MethodErrors& fitted = f->targets[0].methods[0];
  ASSERT_EQ(fitted.method, "facexfer");
  std::printf("with the lid fit: mean e_disp %.2f %% (without %.2f %%)\n", fitted.mean_e_disp, ours.mean_e_disp);
  EXPECT_LT(fitted.mean_e_disp, nearest->mean_e_disp);
  EXPECT_LT(fitted.mean_e_disp, ours.mean_e_disp + 10);
  for (const eval::ShapeError& s : fitted.shapes) EXPECT_LT(s.max_mm, 2 * s.truth_max_mm + 1) << s.shape;
}

// The double transfer onto a remeshed person (picked by name), beside the same protocol through
// the true correspondence both ways (DoubleCell::e_disp_truth) and with the way back the inverse
// of the way there (e_disp_inverse). All beat doing nothing by far.
// The truth is no 3 % either: on the way back its plain barycentrics mix the two lips where the
// person's surface has one row of vertices for both (person-5k-face: 24.7 % against facexfer's
// 13.0 %, `facexfer evaluate --protocol double`). A name that is no target is an error naming it.
TEST_F(ProtocolsTest, DoubleTransferThroughTheTruthOnAPerson) {
  eval::EvalOptions o = options();
  o.targets = {"person-5k-face"};
  eval::EvalInputs in(o);
  auto r = eval::run_double_transfer(in);
  ASSERT_TRUE(r.ok()) << r.status().message();
  std::printf("%s", eval::to_markdown(*r).c_str());
  ASSERT_EQ(r->targets, std::vector<std::string>{"person-5k-face"});
  ASSERT_EQ(r->cells.size(), 2u);
  for (const eval::DoubleCell& c : r->cells) {
    ASSERT_TRUE(std::isfinite(c.e_disp) && std::isfinite(c.e_disp_truth)) << c.expression;
    EXPECT_GT(c.e_disp_truth, 0.0) << c.expression;
    EXPECT_LT(c.e_disp_truth, c.e_disp_baseline / 3) << c.expression;
    EXPECT_LT(c.e_disp, c.e_disp_baseline / 3) << c.expression;
    EXPECT_LT(c.e_disp_inverse, c.e_disp_baseline / 3) << c.expression;
  }
  const auto j = nlohmann::json::parse(eval::to_json(*r));
  EXPECT_TRUE(j["cells"][0]["e_disp_true_correspondence"].is_number());
  EXPECT_TRUE(j["cells"][0]["e_disp_inverse_way_back"].is_number());

  eval::EvalOptions bad = options();
  bad.targets = {"nobody"};
  eval::EvalInputs none(bad);
  auto e = eval::run_double_transfer(none);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.status().message().find("'nobody'"), std::string::npos) << e.status().message();
  EXPECT_NE(e.status().message().find("ict-facekit"), std::string::npos) << e.status().message();
}

// The openings show the gap a reference leaves beside ours. On a remeshed person, the truth's:
// its blink moves the lids (its gap below the neutral's) without closing them, as the generic
// head's deltas on a smaller face do, while the lid fit closes them to the source's gap. On the
// Jeeliz fox, its artist's blink of the same eye (eyeLeftClose), which closes that eye: the
// other eye's morph would leave these lids open.
TEST_F(ProtocolsTest, OpeningsShowAReferencesGapBeside) {
  eval::EvalOptions o = options();
  o.targets = {"person-5k-face", "jeeliz-fox"};
  eval::EvalInputs in(o);
  auto r = eval::run_openings(in);
  ASSERT_TRUE(r.ok()) << r.status().message();
  std::printf("%s", eval::to_markdown(*r).c_str());
  int person_blinks = 0, fox_blinks = 0;
  for (const eval::OpeningRow& w : r->rows) {
    const bool person = w.target == "person-5k-face";
    if (!person && w.expression != "eyeBlink_L") {  // the fox's lips: no artist morph for these
      EXPECT_TRUE(std::isnan(w.reference_gap_mm)) << w.expression << " " << w.pair;
      EXPECT_EQ(w.reference, "") << w.expression;
      continue;
    }
    ASSERT_TRUE(std::isfinite(w.reference_gap_mm)) << w.target << " " << w.expression << " " << w.pair;
    EXPECT_GE(w.reference_gap_mm, 0.0) << w.pair;
    EXPECT_EQ(w.reference, person ? "truth" : "artist's eyeLeftClose") << w.target;
    if (w.expression == "eyeBlink_L") {
      EXPECT_LT(w.reference_gap_mm, w.neutral_gap_mm - 0.5) << w.target << " " << w.pair;  // the reference blinks
      if (person) {
        EXPECT_GT(w.reference_gap_mm, w.expected_mm + 0.5) << w.pair;  // and leaves the lid open
      } else {
        EXPECT_LT(w.reference_gap_mm, w.neutral_gap_mm / 4) << w.pair;  // the artist closes it
      }
      ++(person ? person_blinks : fox_blinks);
    }
  }
  EXPECT_EQ(person_blinks, 2);
  EXPECT_EQ(fox_blinks, 2);
  EXPECT_NE(eval::to_markdown(*r).find("reference mm"), std::string::npos);
  const auto j = nlohmann::json::parse(eval::to_json(*r));
  EXPECT_TRUE(j["rows"][0]["reference_gap_mm"].is_number());
  EXPECT_EQ(j["rows"][0]["reference"], "truth");
}

// The nearest-vertex baseline on the same mesh copies each field exactly.
TEST(NearestVertexCopy, OnItselfIsTheIdentity) {
  auto rig = io::load_rig(data_path("ict-facekit"));
  ASSERT_TRUE(rig.ok()) << rig.status().message();
  const Mesh& m = rig->neutral;
  auto out = eval::nearest_vertex_copy(m, rig->landmarks, m, rig->landmarks, {rig->deltas[0], rig->deltas[5]});
  ASSERT_TRUE(out.ok()) << out.status().message();
  // Duplicate vertices (same position) may copy their twin's delta: count exact matches of positions.
  int64_t off = 0;
  for (int k = 0; k < 2; ++k)
    for (Eigen::Index v = 0; v < m.num_vertices(); ++v)
      off += ((*out)[size_t(k)].row(v) - rig->deltas[k ? 5 : 0].row(v)).norm() > 1e-4f;
  std::printf("nearest-vertex copy onto itself: %lld of %lld rows differ\n", (long long)off,
              (long long)(2 * m.num_vertices()));
  EXPECT_LT(off, m.num_vertices() / 100);
}

// Lids and lips on ICT FaceKit onto itself: the gaps follow the source's (within 0.5 mm).
TEST_F(ProtocolsTest, OpeningsOntoItselfFollowTheSource) {
  eval::EvalInputs in(options());
  auto r = eval::run_openings(in);
  ASSERT_TRUE(r.ok()) << r.status().message();
  std::printf("%s", eval::to_markdown(*r).c_str());
  ASSERT_EQ(r->rows.size(), 5u);  // 2 left-lid pairs + 3 lip pairs
  for (const eval::OpeningRow& w : r->rows) {
    EXPECT_TRUE(std::isfinite(w.gap_mm)) << w.pair;
    EXPECT_NEAR(w.gap_mm, w.expected_mm, 0.5) << w.expression << " " << w.pair;
  }
  EXPECT_EQ(r->lid_rows, 2);
  for (const eval::OpeningRow& w : r->rows) EXPECT_TRUE(std::isnan(w.reference_gap_mm)) << w.pair;  // none here
  EXPECT_TRUE(nlohmann::json::parse(eval::to_json(*r))["rows"][0]["reference_gap_mm"].is_null());
  // eyeBlink_L closes the left lids in the source: the pairs chosen are the ones it moves.
  for (const eval::OpeningRow& w : r->rows)
    if (w.expression == "eyeBlink_L") {
      EXPECT_LT(w.source_gap_mm, 0.5 * w.neutral_gap_mm) << w.pair;
    }
}

// The Jeeliz comparison runs where the boy's landmarks exist, and says what is missing otherwise.
TEST_F(ProtocolsTest, JeelizQuick) {
  eval::EvalOptions o = options();
  eval::EvalInputs in(o);
  auto r = eval::run_jeeliz(in);
  if (!std::filesystem::exists(o.landmarks_dir / "jeeliz-boy.landmarks.json")) {
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("jeeliz-boy.landmarks.json"), std::string::npos) << r.status().message();
    return;
  }
  ASSERT_TRUE(r.ok()) << r.status().message();
  std::printf("%s", eval::to_markdown(*r).c_str());
  ASSERT_EQ(r->morphs.size(), 3u);
  for (const eval::JeelizMorph& m : r->morphs) {
    EXPECT_TRUE(std::isfinite(m.e_disp)) << m.morph;
    EXPECT_TRUE(std::isfinite(m.best_scale)) << m.morph;
    EXPECT_GT(m.ours_max, 0) << m.morph;
    // One-sided morphs: ours moves the same side of the face as the artist's (left/right kept).
    if (m.morph != "mouthOpen") {
      EXPECT_GT(m.side_artist * m.side_ours, 0) << m.morph;
    }
  }
}

}  // namespace
}  // namespace facexfer::testing
