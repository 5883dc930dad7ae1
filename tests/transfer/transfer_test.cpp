// The transfer kernel against its CPU reference and against exact answers, on the shared real
// meshes; the rig transfer end to end through constructed mappings (tests/transfer/test_mappings.h);
// the quality report; the GLB round trip.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "cpu_reference/transfer.h"
#include "host/io/gltf.h"
#include "host/mesh/weld.h"
#include "host/transfer/quality.h"
#include "host/transfer/transfer_map.h"
#include "host/transfer/transfer_rig.h"
#include "kernels/transfer.h"
#include "tests/common/vk_fixture.h"
#include "tests/transfer/assets.h"
#include "tests/transfer/test_mappings.h"

namespace facexfer {
namespace {

using testing::copy_mapping;
using testing::field_error;
using testing::rotation_scale;
using testing::shared_rig;

constexpr const char* kIct = "ict-facekit";

// GPU vs CPU tolerance of the transfer kernel: the two may round the three-term sums
// differently (fused multiply-add), a few float ulps of the field's size.
constexpr double kTransferTolerance = 4e-6;  // relative to the largest displacement

class TransferKernelTest : public testing::VulkanTest {};

size_t index_of(const Rig& rig, const std::string& name) {
  auto it = std::find(rig.names.begin(), rig.names.end(), name);
  EXPECT_NE(it, rig.names.end()) << name;
  return static_cast<size_t>(it - rig.names.begin());
}

TEST_F(TransferKernelTest, IctOntoItselfReturnsItsExpressionsExactly) {
  const Rig& ict = shared_rig(kIct);
  ASSERT_EQ(ict.num_shapes(), 57u);
  const Mapping m = copy_mapping(ict.neutral, ict.landmarks, Eigen::Matrix3f::Identity());
  auto map = transfer::pack_transfer_map(m, ict.neutral, ict.landmarks);
  ASSERT_TRUE(map.ok()) << map.status().message();
  const auto cpu = ref::transfer(*map, ict.deltas);
  auto gpu = kernels::transfer(device(), *map, ict.deltas);
  ASSERT_TRUE(gpu.ok()) << gpu.status().message();
  const auto ec = field_error(cpu, ict.deltas), eg = field_error(*gpu, ict.deltas);
  std::cerr << "ICT onto itself, 57 expressions: CPU max " << ec.max << " mean " << ec.mean << ", GPU max " << eg.max
            << " mean " << eg.mean << " (largest displacement " << ec.scale << " cm)\n";
  // Weights (1, 0, 0) and A = I reproduce every float exactly.
  EXPECT_EQ(ec.max, 0.0);
  EXPECT_EQ(eg.max, 0.0);
}

TEST_F(TransferKernelTest, IctOntoRotatedScaledCopyGivesTheTransformedExpressions) {
  const Rig& ict = shared_rig(kIct);
  const Eigen::Matrix3f M = rotation_scale(30.0f, 1.7f);
  const Mapping m = copy_mapping(ict.neutral, ict.landmarks, M, 5);
  auto map = transfer::pack_transfer_map(m, ict.neutral, ict.landmarks);
  ASSERT_TRUE(map.ok()) << map.status().message();
  std::vector<MatrixX3f> expected;
  for (const MatrixX3f& d : ict.deltas)
    expected.push_back((d.cast<double>() * M.cast<double>().transpose()).cast<float>());
  const auto cpu = ref::transfer(*map, ict.deltas);
  auto gpu = kernels::transfer(device(), *map, ict.deltas);
  ASSERT_TRUE(gpu.ok()) << gpu.status().message();
  const auto ec = field_error(cpu, expected), eg = field_error(*gpu, expected), ep = field_error(*gpu, cpu);
  std::cerr << "ICT onto 1.7 x rotated copy: CPU vs exact max " << ec.max << " mean " << ec.mean
            << "; GPU vs exact max " << eg.max << " mean " << eg.mean << "; GPU vs CPU max " << ep.max << " mean "
            << ep.mean << " (largest displacement " << ec.scale << ")\n";
  EXPECT_LE(ec.max, kTransferTolerance * ec.scale);
  EXPECT_LE(eg.max, kTransferTolerance * ec.scale);
  EXPECT_LE(ep.max, kTransferTolerance * ec.scale);
}

// Every shared mesh: its own shapes (or smooth synthetic fields where it has none), random
// convex barycentrics on each vertex's triangle and a different random map per region, so that
// every index and weight path of the kernel is exercised.
TEST_F(TransferKernelTest, GpuMatchesCpuReferenceOnEverySharedMesh) {
  const std::vector<std::string> rigs = {kIct, "jeeliz-boy", "jeeliz-fox", "mediapipe/canonical_face_model.obj",
                                         "lee-perry-smith/LeePerrySmith.obj"};
  for (const std::string& name : rigs) {
    const Rig& rig = shared_rig(name);
    ASSERT_GT(rig.neutral.num_vertices(), 0) << name;
    std::vector<MatrixX3f> fields = rig.deltas;
    for (int s = 0; fields.size() < 4; ++s) fields.push_back(testing::synthetic_field(rig.neutral, s));
    Mapping m = copy_mapping(rig.neutral, Landmarks{}, Eigen::Matrix3f::Identity(), 9);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.05f, 1.0f), a(-1.5f, 1.5f);
    for (int64_t v = 0; v < m.bary.rows(); ++v) {
      Eigen::Vector3f w(u(rng), u(rng), u(rng));
      m.bary.row(v) = (w / w.sum()).transpose();
    }
    for (auto& A : m.region_maps)
      for (int i = 0; i < 9; ++i) A.data()[i] = a(rng);
    auto map = transfer::pack_transfer_map(m, rig.neutral, {});
    ASSERT_TRUE(map.ok()) << map.status().message();
    const auto cpu = ref::transfer(*map, fields);
    auto gpu = kernels::transfer(device(), *map, fields);
    ASSERT_TRUE(gpu.ok()) << gpu.status().message();
    const auto e = field_error(*gpu, cpu);
    std::cerr << name << " (" << rig.neutral.num_vertices() << " vertices, " << fields.size()
              << " fields): GPU vs CPU max " << e.max << " mean " << e.mean << " (largest " << e.scale << ")\n";
    EXPECT_LE(e.max, kTransferTolerance * e.scale) << name;
  }
}

TEST_F(TransferKernelTest, LandmarkVertexTakesItsSurfaceLandmarksDisplacement) {
  const Rig& ict = shared_rig(kIct);
  const Eigen::Matrix3f M = rotation_scale(-20.0f, 0.8f);
  Mapping m = copy_mapping(ict.neutral, ict.landmarks, M);
  // Source landmark 30 (nose tip) becomes a surface point on some other triangle.
  const int32_t t = 1234;
  m.source_landmarks.points[30] = SurfacePoint{-1, t, Eigen::Vector3f(0.2f, 0.5f, 0.3f)};
  const size_t shape = index_of(ict, "jawOpen");
  auto map = transfer::pack_transfer_map(m, ict.neutral, ict.landmarks);
  ASSERT_TRUE(map.ok()) << map.status().message();
  auto gpu = kernels::transfer(device(), *map, {ict.deltas[shape]});
  ASSERT_TRUE(gpu.ok()) << gpu.status().message();
  const MatrixX3f& d = ict.deltas[shape];
  Eigen::Vector3f s = Eigen::Vector3f::Zero();
  for (int k = 0; k < 3; ++k) s += m.source_landmarks.points[30].bary[k] * d.row(ict.neutral.F(t, k)).transpose();
  const Eigen::Vector3f want = M * s;
  const int32_t p = ict.landmarks.points[30].vertex;
  ASSERT_GE(p, 0);
  const Eigen::Vector3f got = (*gpu)[0].row(p).transpose();
  EXPECT_LE((got - want).norm(), 1e-5 * (1 + want.norm())) << got.transpose() << " vs " << want.transpose();
  EXPECT_GT((want - M * d.row(p).transpose()).norm(), 1e-3) << "the test's landmark must move differently";
  // Landmark 31 (a vertex landmark) keeps its own vertex's displacement.
  const int32_t q = ict.landmarks.points[31].vertex;
  EXPECT_LE(((*gpu)[0].row(q).transpose() - M * d.row(q).transpose()).norm(), 1e-5);
}

TEST_F(TransferKernelTest, MappingOfAnotherMeshIsAClearError) {
  const Rig& ict = shared_rig(kIct);
  const Rig& boy = shared_rig("jeeliz-boy");
  const Mapping m = copy_mapping(ict.neutral, ict.landmarks, Eigen::Matrix3f::Identity());
  transfer::TransferOptions o;
  auto r = transfer::transfer_rig_with_mapping(ict, boy, m, o, &device(), {}, "map.bin");
  ASSERT_FALSE(r.ok());
  const std::string msg = r.status().message();
  std::cerr << msg << "\n";
  EXPECT_NE(msg.find("map.bin"), std::string::npos);
  EXPECT_NE(msg.find(std::to_string(ict.neutral.num_vertices())), std::string::npos);
  EXPECT_NE(msg.find(std::to_string(boy.neutral.num_vertices())), std::string::npos);

  o.shapes = {"jawOpen", "noSuchShape"};
  auto r2 = transfer::transfer_rig_with_mapping(ict, ict, m, o, &device());
  ASSERT_FALSE(r2.ok());
  EXPECT_NE(r2.status().message().find("noSuchShape"), std::string::npos) << r2.status().message();
}

// Transferring a rig onto its own neutral gives back its expressions: exactly without smoothing,
// and within a small displacement error with the default smoothing (the data term keeps them).
TEST_F(TransferKernelTest, RigOntoItsOwnNeutralReturnsItsExpressions) {
  const Rig& ict = shared_rig(kIct);
  const Mapping m = copy_mapping(ict.neutral, ict.landmarks, Eigen::Matrix3f::Identity());
  transfer::TransferOptions o;
  o.shapes = {"jawOpen", "eyeBlink_L", "mouthSmile_R", "browInnerUp_L", "mouthPucker", "cheekPuff_L"};
  o.smooth = false;
  auto raw = transfer::transfer_rig_with_mapping(ict, ict, m, o, &device());
  ASSERT_TRUE(raw.ok()) << raw.status().message();
  o.smooth = true;
  auto smooth = transfer::transfer_rig_with_mapping(ict, ict, m, o, &device());
  ASSERT_TRUE(smooth.ok()) << smooth.status().message();
  ASSERT_EQ(smooth->rig.names, o.shapes);
  for (size_t i = 0; i < o.shapes.size(); ++i) {
    const MatrixX3f& want = ict.deltas[index_of(ict, o.shapes[i])];
    const double raw_err = (raw->rig.deltas[i] - want).cwiseAbs().maxCoeff();
    const double num = (smooth->rig.deltas[i] - want).rowwise().norm().sum();
    const double den = want.rowwise().norm().sum();
    const double e_disp = 100.0 * num / den;
    std::cerr << o.shapes[i] << ": no smoothing max error " << raw_err << " cm; default smoothing e_disp " << e_disp
              << " %, max error " << (smooth->rig.deltas[i] - want).rowwise().norm().maxCoeff() << " cm\n";
    EXPECT_EQ(raw_err, 0.0);
    EXPECT_LT(e_disp, 3.5) << o.shapes[i];  // the defaults' cost (cpu_reference/tv_smooth.h)
    // Landmarks are fixed by the smoother.
    for (const auto& p : ict.landmarks.points)
      EXPECT_EQ(smooth->rig.deltas[i].row(p.vertex), want.row(p.vertex)) << "landmark vertex " << p.vertex;
  }
  // The target keeps its UVs and polygons.
  EXPECT_EQ(smooth->rig.neutral.polygon_sizes, ict.neutral.polygon_sizes);
  EXPECT_EQ(smooth->rig.neutral.UV, ict.neutral.UV);
}

TEST_F(TransferKernelTest, QualityReportMatchesTheSourceOnACopyAndFlagsACrossing) {
  const Rig& ict = shared_rig(kIct);
  const Eigen::Matrix3f M = rotation_scale(15.0f, 2.0f);
  Rig target;
  target.neutral = ict.neutral;
  target.neutral.V = ict.neutral.V * M.transpose();
  target.landmarks = ict.landmarks;
  const Mapping m = copy_mapping(ict.neutral, ict.landmarks, M);
  Rig source = ict;
  // A shape that pushes the lower lip up through the upper one: jawOpen reversed, doubled.
  source.names.push_back("jawClosedThrough");
  source.deltas.push_back(-2.0f * ict.deltas[index_of(ict, "jawOpen")]);
  transfer::TransferOptions o;
  o.shapes = {"eyeBlink_L", "jawOpen", "jawClosedThrough"};
  o.smooth = false;
  auto r = transfer::transfer_rig_with_mapping(source, target, m, o, &device());
  ASSERT_TRUE(r.ok()) << r.status().message();
  std::cerr << transfer::quality_table(r->quality);
  ASSERT_EQ(r->quality.size(), 3u);
  for (const auto& q : r->quality) {
    EXPECT_EQ(q.flipped_triangles, q.source_flipped) << q.name;  // a similarity flips nothing new
    EXPECT_NEAR(q.displacement_ratio, 1.0, 1e-4) << q.name;
    ASSERT_EQ(q.gaps.size(), 7u);
    for (const auto& g : q.gaps) EXPECT_NEAR(g.gap, g.expected_gap, 1e-4 * (1 + g.gap)) << q.name << " " << g.name;
  }
  const auto& blink = r->quality[0];
  EXPECT_LT(blink.gaps[2].gap, 0.2 * blink.gaps[2].neutral_gap) << "left lid closes";
  EXPECT_TRUE(blink.warnings.empty()) << blink.warnings.front();
  const auto& through = r->quality[2];
  EXPECT_TRUE(through.gaps[5].crossed);
  EXPECT_TRUE(through.gaps[5].crossed_in_source);
  EXPECT_FALSE(r->quality[1].gaps[5].crossed);
  // The target crosses where the source does not: flagged.
  auto q = transfer::compute_quality({&ict.neutral, &ict.landmarks, &target.neutral, &target.landmarks, 2.0},
                                     "made up", ict.deltas[index_of(ict, "jawOpen")], r->rig.deltas[2]);
  EXPECT_TRUE(q.gaps[5].crossed && !q.gaps[5].crossed_in_source);
  ASSERT_FALSE(q.warnings.empty());
  EXPECT_NE(transfer::quality_json(r->quality).find("\"crossed\": true"), std::string::npos);
  // A mouth that does not open when the source's does (a target without a mouth slit): flagged.
  auto shut = transfer::compute_quality({&ict.neutral, &ict.landmarks, &target.neutral, &target.landmarks, 2.0},
                                        "shut", ict.deltas[index_of(ict, "jawOpen")],
                                        MatrixX3f::Zero(target.neutral.num_vertices(), 3));
  EXPECT_TRUE(std::any_of(shut.warnings.begin(), shut.warnings.end(), [](const std::string& w) {
    return w.find("lips middle: the gap changes by 0") != std::string::npos;
  })) << (shut.warnings.empty() ? "no warnings" : shut.warnings.front());
  for (const auto& g : shut.gaps) EXPECT_TRUE(g.measurable()) << g.name;
  // The same with the target's lower middle inner-lip landmark (66) on the upper one's vertex, as
  // a closed mouth's landmarks land on a remeshed face: that gap measures nothing, so no warning
  // names it; the other pairs still warn.
  Landmarks joined = target.landmarks;
  joined.points[66] = joined.points[62];
  auto one = transfer::compute_quality({&ict.neutral, &ict.landmarks, &target.neutral, &joined, 2.0}, "joined",
                                       ict.deltas[index_of(ict, "jawOpen")],
                                       MatrixX3f::Zero(target.neutral.num_vertices(), 3));
  ASSERT_EQ(one.gaps.size(), 7u);
  EXPECT_FALSE(one.gaps[5].measurable());
  EXPECT_TRUE(one.gaps[4].measurable() && one.gaps[6].measurable());
  for (const std::string& w : one.warnings) EXPECT_EQ(w.find("lips middle"), std::string::npos) << w;
  EXPECT_TRUE(std::any_of(one.warnings.begin(), one.warnings.end(),
                          [](const std::string& w) { return w.find("lips left") != std::string::npos; }));
  EXPECT_NE(transfer::quality_json({one}).find("\"measurable\": false"), std::string::npos);
  // ICT FaceKit's neutral lips touch. On a target whose neutral mouth is a little open, a shape
  // that leaves the lips alone does not "close them in the source".
  Mesh ajar = ict.neutral;
  ajar.V += 0.1f * ict.deltas[index_of(ict, "jawOpen")];
  const auto brow = index_of(ict, "browInnerUp_L");
  auto b = transfer::compute_quality({&ict.neutral, &ict.landmarks, &ajar, &ict.landmarks, 1.0}, "brow",
                                     ict.deltas[brow], ict.deltas[brow]);
  EXPECT_GT(b.gaps[5].neutral_gap, 0.2);  // cm: the lips part by more than 2 mm
  EXPECT_TRUE(b.warnings.empty()) << b.warnings.front();
}

TEST_F(TransferKernelTest, SavedGlbReloadsWithTheSameMorphTargets) {
  const Rig& ict = shared_rig(kIct);
  const Mapping m = copy_mapping(ict.neutral, ict.landmarks, rotation_scale(10.0f, 1.0f));
  transfer::TransferOptions o;
  o.shapes = {"jawOpen", "eyeBlink_R", "mouthFunnel"};
  auto r = transfer::transfer_rig_with_mapping(ict, ict, m, o, &device());
  ASSERT_TRUE(r.ok()) << r.status().message();
  const auto path = testing::temp_dir("glb") / "out.glb";
  ASSERT_TRUE(io::save_rig(r->rig, path).ok());
  auto back = io::read_gltf(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->names, r->rig.names);
  ASSERT_EQ(back->neutral.num_vertices(), r->rig.neutral.num_vertices());
  ASSERT_EQ(back->num_shapes(), 3u);
  for (size_t k = 0; k < 3; ++k) EXPECT_EQ((back->deltas[k] - r->rig.deltas[k]).cwiseAbs().maxCoeff(), 0.0f);
  ASSERT_EQ(back->landmarks.points.size(), 68u);
  EXPECT_EQ(back->landmarks.points[30].vertex, ict.landmarks.points[30].vertex);
}

// The scale the quality report expects: the median of cbrt|det A_r| over the regions.
// ICT FaceKit's PupilDilate_L moves the left iris only. Onto a target that maps to the skin alone
// (a scan has no eyeballs) nothing is carried: a note, not a "largest displacement 0 x the
// source's" to look at. The reached vertices are the corners of the triangles mapped onto.
TEST(SelectShapes, TakesOtherSpellingsAndBothHalvesOfAnArkitSum) {
  Rig rig;
  rig.names = {"jawOpen", "eyeBlink_L", "eyeBlink_R", "browInnerUp_L", "browInnerUp_R", "mouthLeft"};
  rig.deltas.assign(rig.names.size(), MatrixX3f());
  auto all = transfer::select_shapes(rig, {});
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->size(), rig.names.size());
  // Exact names, ARKit's spellings, and ARKit's browInnerUp as both halves, in the order asked.
  auto r = transfer::select_shapes(rig, {"eyeBlinkRight", "jawOpen", "browInnerUp", "mouthLeft"});
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(*r, (std::vector<size_t>{2, 0, 3, 4, 5}));
  // A shape asked for twice, under either spelling, and an unknown name are errors.
  auto twice = transfer::select_shapes(rig, {"eyeBlinkLeft", "eyeBlink_L"});
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.status().message().find("'eyeBlink_L' is asked for twice (as 'eyeBlinkLeft' and 'eyeBlink_L')"),
            std::string::npos) << twice.status().message();
  auto same = transfer::select_shapes(rig, {"jawOpen", "jawOpen"});
  ASSERT_FALSE(same.ok());
  EXPECT_NE(same.status().message().find("'jawOpen' is asked for twice"), std::string::npos);
  auto unknown = transfer::select_shapes(rig, {"eyeBlinkLeftt"});
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.status().message().find("no shape 'eyeBlinkLeftt' (it has: jawOpen, eyeBlink_L"), std::string::npos)
      << unknown.status().message();
  // "mouth" matches no shape by itself, nor as a pair of halves (mouthLeft has no mouthRight).
  EXPECT_FALSE(transfer::select_shapes(rig, {"mouth"}).ok());
}

TEST(Quality, AShapeMovingOnlyWhatNoTargetVertexReachesIsANoteNotAWarning) {
  const Rig& ict = shared_rig(kIct);
  const auto pupil = index_of(ict, "PupilDilate_L");
  Mapping skin;
  for (int32_t t = 0; t < ict.neutral.num_faces(); ++t)
    if ((ict.neutral.F.row(t).array() < 9409).all()) skin.source_triangle.push_back(t);  // the face part
  const std::vector<uint8_t> reached = transfer::reached_source_vertices(skin, ict.neutral);
  ASSERT_EQ(reached.size(), size_t(ict.neutral.num_vertices()));
  EXPECT_EQ(std::count(reached.begin(), reached.end(), 1), 9409);
  const MatrixX3f nothing = MatrixX3f::Zero(ict.neutral.num_vertices(), 3);
  transfer::QualityInputs in{&ict.neutral, &ict.landmarks, &ict.neutral, &ict.landmarks, 1.0};
  const auto unaware = transfer::compute_quality(in, "PupilDilate_L", ict.deltas[pupil], nothing);
  ASSERT_FALSE(unaware.warnings.empty()) << "without the reached vertices the empty shape is flagged";
  in.source_reached = &reached;
  const auto q = transfer::compute_quality(in, "PupilDilate_L", ict.deltas[pupil], nothing);
  EXPECT_LT(q.source_reached_max_displacement, 0.01 * q.source_max_displacement);
  EXPECT_TRUE(q.warnings.empty()) << q.warnings.front();
  ASSERT_EQ(q.notes.size(), 1u);
  EXPECT_NE(q.notes[0].find("no counterpart"), std::string::npos) << q.notes[0];
  EXPECT_NE(transfer::quality_table({q}).find("ok (note: "), std::string::npos);
  EXPECT_NE(transfer::quality_json({q}).find("\"notes\": ["), std::string::npos);
  // A shape that moves the skin is measured against the skin's motion, as before.
  const auto jaw = index_of(ict, "jawOpen");
  const auto j = transfer::compute_quality(in, "jawOpen", ict.deltas[jaw], ict.deltas[jaw]);
  EXPECT_TRUE(j.notes.empty());
  EXPECT_NEAR(j.displacement_ratio * j.source_reached_max_displacement, j.max_displacement, 1e-6);
}

// Flipped triangles smaller than a tenth of the median one make a note, not a warning: Lee
// Perry-Smith's scan folds tiny triangles at the eye corners, and eyeLookIn_R flips 14 of them,
// moving at most 0.037 units, under 6 % of the mouth's width (17 of the 57 shapes were flagged
// for a look, 5 now); cheekPuff_R flips triangles of more than half the median size beside the
// nostril, and keeps its warning.
TEST(Quality, SmallTrianglesFlippingAndAnUnreachedPupilMakeNotesNotWarnings) {
  const Rig lps = testing::rig_with_sidecar("lee-perry-smith/LeePerrySmith.obj", "lee-perry-smith.landmarks.json");
  ASSERT_EQ(lps.landmarks.points.size(), size_t(kNumLandmarks));
  transfer::TransferOptions o;
  o.shapes = {"eyeLookIn_R", "cheekPuff_R", "PupilDilate_R"};
  auto r = transfer::transfer_rig(shared_rig(kIct), lps, o, nullptr);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const transfer::ShapeQuality &look = r->quality.at(0), &puff = r->quality.at(1);
  std::printf("eyeLookIn_R: %lld flipped, %lld small; cheekPuff_R: %lld flipped, %lld small (source %lld)\n",
              (long long)look.flipped_triangles, (long long)look.flipped_small, (long long)puff.flipped_triangles,
              (long long)puff.flipped_small, (long long)puff.source_flipped);
  EXPECT_GT(look.flipped_triangles, 2);  // past the allowance for a source that flips none
  EXPECT_EQ(look.flipped_small, look.flipped_triangles);
  EXPECT_TRUE(look.warnings.empty()) << look.warnings.front();
  ASSERT_FALSE(look.notes.empty());
  EXPECT_NE(look.notes.front().find("under a tenth of the median triangle's area"), std::string::npos)
      << look.notes.front();
  EXPECT_GT(puff.flipped_triangles - puff.flipped_small, puff.source_flipped + 2);
  ASSERT_FALSE(puff.warnings.empty());
  EXPECT_NE(puff.warnings.front().find("triangles flipped"), std::string::npos) << puff.warnings.front();
  EXPECT_NE(transfer::quality_json(r->quality).find("\"flipped_small_triangles\""), std::string::npos);
  // PupilDilate_R reaches the scan through a triangle at the iris's rim: about 1 % of its largest
  // displacement, nothing to carry (a note).
  const transfer::ShapeQuality& pupil = r->quality.at(2);
  EXPECT_LT(pupil.source_reached_max_displacement, 0.05 * pupil.source_max_displacement);
  EXPECT_GT(pupil.source_reached_max_displacement, 0.01 * pupil.source_max_displacement);
  EXPECT_TRUE(pupil.warnings.empty());
  ASSERT_FALSE(pupil.notes.empty());
  EXPECT_NE(pupil.notes.front().find("no counterpart"), std::string::npos) << pupil.notes.front();
}

TEST(Quality, DisplacementScaleIsTheMapsMedianScale) {
  Mapping m;
  EXPECT_EQ(transfer::displacement_scale(m), 1.0);
  m.region_maps.assign(5, Eigen::Matrix3f::Identity() * 2.0f);
  m.region_maps[0] = Eigen::Matrix3f::Identity() * 9.0f;  // one outlier region does not move the median
  m.region_maps[1] = -Eigen::Matrix3f::Identity() * 2.0f;  // a reflection counts by its size
  EXPECT_NEAR(transfer::displacement_scale(m), 2.0, 1e-6);
}


// Lee Perry-Smith written one piece per triangle (each triangle with its own three vertices, as
// Blender writes a flat-shaded import; the mesh's own vertices first, in their order, then the
// copies): with the seams welded (MappingOptions::weld_seams) every copy moves exactly as the
// unsplit mesh's vertex does, in every shape, smoothed or not; without, the copies of one point
// part (the mesh tears open along its edges).
TEST(TransferRig, ASourceInOnePiecePerTriangleGivesTheSameTransfer) {
  // A source rig as exporters write one in pieces (here the extreme: every triangle its own
  // piece); its shapes move the copies of a point alike.
  const Rig& plain = shared_rig(kIct);
  const Rig target = testing::rig_with_sidecar("lee-perry-smith/LeePerrySmith.obj", "lee-perry-smith.landmarks.json");
  const auto n = plain.neutral.num_vertices();
  std::vector<int32_t> original;
  const Rig split = testing::split_per_triangle(plain, original);
  ASSERT_GT(split.neutral.num_vertices(), 2 * n);
  transfer::TransferOptions o;
  o.shapes = {"jawOpen", "eyeBlink_L", "mouthSmile_R", "browInnerUp_L", "mouthClose"};
  auto a = transfer::transfer_rig(plain, target, o, nullptr);
  auto b = transfer::transfer_rig(split, target, o, nullptr);
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok()) << b.status().message();
  int64_t entries_differ = 0;
  for (size_t v = 0; v < a->mapping.source_triangle.size(); ++v)
    entries_differ += b->mapping.source_triangle[v] != a->mapping.source_triangle[v] ||
                      b->mapping.bary.row(Eigen::Index(v)) != a->mapping.bary.row(Eigen::Index(v)) ||
                      b->mapping.offset[v] != a->mapping.offset[v];
  EXPECT_EQ(entries_differ, 0);
  // The split's copies, and ICT FaceKit's own coincident vertices that every shape moves alike.
  const int64_t own = transfer::source_seams(plain).copies();
  EXPECT_EQ(b->mapping_report.source_seam_copies, split.neutral.num_vertices() - n + own);
  EXPECT_EQ(a->mapping_report.source_seam_copies, own);
  EXPECT_EQ(b->mapping.num_source_vertices, split.neutral.num_vertices());  // the split source's own counts
  for (size_t k = 0; k < o.shapes.size(); ++k) {
    const double largest = a->rig.deltas[k].rowwise().norm().maxCoeff();
    EXPECT_EQ((b->rig.deltas[k] - a->rig.deltas[k]).cwiseAbs().maxCoeff(), 0.0f) << o.shapes[k];
    EXPECT_GT(largest, 0.0) << o.shapes[k];
  }
  // Without the weld every face of the source is a border (mouthSmile_R 26 % of its largest
  // displacement off).
  o.mapping.weld_seams = false;
  auto c = transfer::transfer_rig(split, target, o, nullptr);
  ASSERT_TRUE(c.ok()) << c.status().message();
  double worst = 0;
  for (size_t k = 0; k < o.shapes.size(); ++k)
    worst = std::max(worst, double((c->rig.deltas[k] - a->rig.deltas[k]).rowwise().norm().maxCoeff() /
                                   a->rig.deltas[k].rowwise().norm().maxCoeff()));
  std::printf("unwelded split source: worst %.3g of a shape's largest displacement\n", worst);
  EXPECT_GT(worst, 0.05);
  // Copies that a shape moves apart stay apart: ICT FaceKit has 468 vertices at the place of
  // another (around the eyes), of which only those its shapes move alike weld.
  int32_t coincident = 0;
  const Csr runs = coincident_runs(plain.neutral, kSeamWeldTolerance);
  for (size_t r = 0; r + 1 < runs.offsets.size(); ++r) coincident += runs.offsets[r + 1] - runs.offsets[r] - 1;
  EXPECT_GT(coincident, own);
  EXPECT_GT(own, 0);
}

TEST(TransferRig, AMeshInOnePiecePerTriangleMovesAsTheMeshItself) {
  const Rig& ict = shared_rig(kIct);
  const Rig plain = testing::rig_with_sidecar("lee-perry-smith/LeePerrySmith.obj", "lee-perry-smith.landmarks.json");
  ASSERT_FALSE(plain.landmarks.empty());
  const auto n = plain.neutral.num_vertices();
  std::vector<int32_t> original;  // of each split vertex
  const Rig split = testing::split_per_triangle(plain, original);
  ASSERT_GT(split.neutral.num_vertices(), 3 * n);  // about six copies of a point
  for (bool smooth : {false, true}) {
    transfer::TransferOptions o;
    o.smooth = smooth;
    o.shapes = {"jawOpen", "eyeBlink_L", "mouthSmile_R", "browInnerUp_L", "mouthClose"};
    auto a = transfer::transfer_rig(ict, plain, o, nullptr);
    auto b = transfer::transfer_rig(ict, split, o, nullptr);
    ASSERT_TRUE(a.ok()) << a.status().message();
    ASSERT_TRUE(b.ok()) << b.status().message();
    EXPECT_EQ(b->mapping_report.target_seam_copies, split.neutral.num_vertices() - n);
    int64_t entries_differ = 0;
    for (size_t v = 0; v < original.size(); ++v) {
      const int32_t p = original[v];
      entries_differ += b->mapping.source_triangle[v] != a->mapping.source_triangle[size_t(p)] ||
                        b->mapping.bary.row(Eigen::Index(v)) != a->mapping.bary.row(p) ||
                        b->mapping.offset[v] != a->mapping.offset[size_t(p)];
    }
    EXPECT_EQ(entries_differ, 0);
    // The lid fit names the vertices of the unsplit mesh's fit, each with all its copies.
    auto originals = [&](const std::vector<int32_t>& list) {
      std::vector<int32_t> out;
      for (int32_t v : list) out.push_back(original[size_t(v)]);
      std::sort(out.begin(), out.end());
      out.erase(std::unique(out.begin(), out.end()), out.end());
      return out;
    };
    auto sorted = [](std::vector<int32_t> list) {  // the moves come eye by eye
      std::sort(list.begin(), list.end());
      return list;
    };
    EXPECT_EQ(originals(b->lid_fit.vertex), a->lid_fit.vertex);
    EXPECT_EQ(originals(b->lid_fit.move_vertex), sorted(a->lid_fit.move_vertex));
    EXPECT_GT(b->lid_fit.vertex.size(), a->lid_fit.vertex.size());
    EXPECT_EQ(b->torn_vertices, a->torn_vertices);
    for (size_t k = 0; k < o.shapes.size(); ++k) {
      double worst = 0;
      for (size_t v = 0; v < original.size(); ++v)
        worst = std::max(worst, double((b->rig.deltas[k].row(Eigen::Index(v)) -
                                        a->rig.deltas[k].row(original[v])).cwiseAbs().maxCoeff()));
      EXPECT_EQ(worst, 0.0) << o.shapes[k] << (smooth ? " smoothed" : "");
    }
  }
  // Without the weld the pieces go their own ways.
  transfer::TransferOptions o;
  o.shapes = {"jawOpen"};
  o.mapping.weld_seams = false;
  auto c = transfer::transfer_rig(ict, split, o, nullptr);
  ASSERT_TRUE(c.ok()) << c.status().message();
  const MatrixX3f& d = c->rig.deltas[0];
  double apart = 0;
  std::vector<int32_t> first_copy(static_cast<size_t>(n), -1);
  for (size_t v = 0; v < original.size(); ++v) {
    int32_t& f = first_copy[size_t(original[v])];
    if (f < 0) f = static_cast<int32_t>(v);
    apart = std::max(apart, double((d.row(Eigen::Index(v)) - d.row(f)).norm()));
  }
  const double largest = d.rowwise().norm().maxCoeff();
  std::cerr << "one piece per triangle, unwelded: copies of one point up to " << apart << " apart (largest "
            << "displacement " << largest << ")\n";
  EXPECT_GT(apart, 0.05 * largest);
}

}  // namespace
}  // namespace facexfer
