// build_mapping end to end on real meshes: identity, GPU/CPU parity.
#include "host/mapping/build_mapping.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <cstdlib>
#include <cstring>
#include <numeric>
#include <set>

#include "host/io/landmarks_json.h"
#include "host/io/obj.h"
#include "host/mapping/face_template.h"
#include "host/mapping/remesh.h"
#include "host/mesh/adjacency.h"
#include "tests/common/test_data.h"
#include "tests/common/vk_fixture.h"
#include "tests/mapping/mapping_fixture.h"

namespace facexfer::testing {
namespace {

using mapping::build_mapping;
using mapping::MappingDetail;
using mapping::MappingOptions;
using mapping::MappingReport;

// The remeshed person of the ground-truth test, made once: a new ICT person (identity modes
// 000-004 at +-2.5, 12 mm from the generic head on average), its skin (face, head and neck:
// vertices 0-11247) resampled by rays to another topology and resolution, with landmarks placed at
// the person's landmark positions.
struct Person {
  Rig rig;
  mapping::Remeshed remeshed;
  Landmarks landmarks;  // on remeshed.mesh
};

const Person& remeshed_person() {
  static const Person p = [] {
    Person out;
    auto person = mapping::make_ict_person(data_path("ict-facekit"), {2.5f, -2.5f, 2.5f, -2.5f, 2.5f});
    EXPECT_TRUE(person.ok()) << person.status().message();
    if (!person.ok()) return out;
    out.rig = std::move(person).value();
    std::vector<char> keep(static_cast<size_t>(out.rig.neutral.num_faces()), 0);
    for (Eigen::Index t = 0; t < out.rig.neutral.num_faces(); ++t)
      keep[t] = out.rig.neutral.F.row(t).maxCoeff() < 11248;
    auto re = mapping::remesh_by_rays(out.rig.neutral, keep, {});
    EXPECT_TRUE(re.ok()) << re.status().message();
    if (!re.ok()) return out;
    out.remeshed = std::move(re).value();
    out.landmarks =
        mapping::landmarks_at(out.remeshed.mesh, landmark_positions(out.rig.neutral, out.rig.landmarks));
    return out;
  }();
  return p;
}

// The CPU reference mapping of ICT onto `target`, with its report (detail kept), cached by name.
struct CachedMapping {
  Mapping mapping;
  MappingReport report;
};
const CachedMapping& cpu_mapping(const std::string& name, const Mesh& target, const Landmarks& landmarks) {
  static std::map<std::string, CachedMapping> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  const LandmarkedMesh& ict = ict_neutral();
  CachedMapping c;
  MappingOptions opt;
  opt.keep_detail = true;
  auto m = build_mapping(ict.mesh, ict.landmarks, target, landmarks, opt, nullptr, &c.report);
  EXPECT_TRUE(m.ok()) << name << ": " << m.status().message();
  if (m.ok()) c.mapping = std::move(m).value();
  return cache.emplace(name, std::move(c)).first->second;
}

// Every target the mapping tests use: ICT itself, the remeshed person, the shared meshes with
// landmarks.
struct Target {
  std::string name;
  const Mesh* mesh;
  const Landmarks* landmarks;
};
std::vector<Target> all_targets() {
  std::vector<Target> t;
  t.push_back({"ict-facekit", &ict_neutral().mesh, &ict_neutral().landmarks});
  t.push_back({"remeshed-person", &remeshed_person().remeshed.mesh, &remeshed_person().landmarks});
  for (const LandmarkedMesh& m : landmarked_shared_meshes())
    if (m.name != "ict-facekit") t.push_back({m.name, &m.mesh, &m.landmarks});
  return t;
}

class BuildMappingTest : public VulkanTest {};

// Mapping a mesh onto itself sends every vertex to its own position (offset ~0). CPU reference.
TEST(BuildMapping, IdentityIctCpu) {
  const LandmarkedMesh& ict = ict_neutral();
  const CachedMapping& c = cpu_mapping("ict-facekit", ict.mesh, ict.landmarks);
  std::printf("%s", c.report.format(false).c_str());
  const MatrixX3f p = mapping::mapped_positions(c.mapping, ict.mesh);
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
  double max_offset = 0;
  for (float o : c.mapping.offset) max_offset = std::max(max_offset, double(std::abs(o)));
  EXPECT_LT(max_offset, 1e-3);
}

// The chunk pruning of project (cpu_reference/project.h) changes no result: the same problems
// scanned with boxes that cover everything (nothing skipped), or with their candidate lists in
// another order, give identical output.
TEST(BuildMapping, ChunkPruningIsExact) {
  for (const Target& t : all_targets()) {
    const CachedMapping& c = cpu_mapping(t.name, *t.mesh, *t.landmarks);
    ref::ProjectProblem pr = c.report.detail.problem;
    pr.chunks = ref::project_chunks(pr);
    ref::ProjectResult pruned, full, ascending;
    ref::project(pr, pruned);
    // The same lists in ascending id order (not build_mapping's Morton order): only the work
    // may change, the tie rule names ids.
    ref::ProjectProblem sorted = pr;
    for (size_t l = 0; l + 1 < sorted.candidates.offsets.size(); ++l)
      std::sort(sorted.candidates.items.begin() + sorted.candidates.offsets[l],
                sorted.candidates.items.begin() + sorted.candidates.offsets[l + 1]);
    EXPECT_NE(sorted.candidates.items, pr.candidates.items) << t.name << ": the lists were in id order already";
    sorted.chunks = ref::project_chunks(sorted);
    ref::project(sorted, ascending);
    // Boxes that rule nothing out, chunks and groups.
    for (auto* boxes : {&pr.chunks.boxes, &pr.chunks.group_boxes})
      for (size_t k = 0; k < boxes->size(); ++k)
        (*boxes)[k] = (k % 6 < 3 ? -1 : 1) * std::numeric_limits<float>::infinity();
    ref::project(pr, full);
    for (const ref::ProjectResult* r : {&full, &ascending}) {
      const char* what = r == &full ? "unpruned" : "lists in id order";
      EXPECT_EQ(pruned.triangle, r->triangle) << t.name << ", " << what;
      EXPECT_EQ(pruned.offset, r->offset) << t.name << ", " << what;
      EXPECT_EQ((pruned.bary - r->bary).cwiseAbs().maxCoeff(), 0.0f) << t.name << ", " << what;
    }
  }
}

// project's vector loops (a chunk's 8 candidates at once, ProjectLoops::kFastest) give the plain
// loops' bits on every shared mesh: triangles, barycentrics, offsets and distances.
TEST(BuildMapping, ProjectVectorLoopsGiveThePlainLoopsBits) {
  if (!ref::project_simd_loops_available()) GTEST_SKIP() << "no AVX2 on this CPU: only the plain loops run";
  for (const Target& t : all_targets()) {
    const CachedMapping& c = cpu_mapping(t.name, *t.mesh, *t.landmarks);
    ref::ProjectProblem pr = c.report.detail.problem;
    pr.chunks = ref::project_chunks(pr);
    ref::ProjectResult fast, plain;
    ref::project(pr, fast, ref::ProjectLoops::kFastest);
    ref::project(pr, plain, ref::ProjectLoops::kPlain);
    EXPECT_EQ(fast.triangle, plain.triangle) << t.name;
    EXPECT_EQ(fast.offset, plain.offset) << t.name;
    EXPECT_EQ(fast.distance, plain.distance) << t.name;
    ASSERT_EQ(fast.bary.size(), plain.bary.size());
    EXPECT_EQ(std::memcmp(fast.bary.data(), plain.bary.data(), sizeof(float) * size_t(fast.bary.size())), 0) << t.name;
    std::printf("%s: %lld points, vector and plain loops identical\n", t.name.c_str(), (long long)pr.points.rows());
  }
}

// Landmarks given as vertices pin them (they take their landmark's displacement); the same
// landmarks as surface points, even exactly on those vertices, pin nothing.
TEST(BuildMapping, OnlyVertexLandmarksArePinned) {
  const LandmarkedMesh& ict = ict_neutral();
  const CachedMapping& c = cpu_mapping("ict-facekit", ict.mesh, ict.landmarks);
  std::set<int32_t> distinct;
  for (const SurfacePoint& p : ict.landmarks.points) distinct.insert(p.vertex);
  EXPECT_EQ(c.mapping.landmark_target_vertex.size(), distinct.size());
  EXPECT_EQ(c.report.displacement_scale, 1.0);
  EXPECT_NEAR(c.report.size_ratio, 1.0, 1e-5);

  Landmarks as_points = ict.landmarks;
  const Csr inc = vertex_faces(ict.mesh.F, ict.mesh.num_vertices());
  for (SurfacePoint& p : as_points.points) {
    const int32_t t = inc.items[size_t(inc.offsets[size_t(p.vertex)])];
    p.triangle = t;
    for (int k = 0; k < 3; ++k) p.bary(k) = ict.mesh.F(t, k) == p.vertex ? 1.0f : 0.0f;
    p.vertex = -1;
  }
  mapping::MappingOptions o;
  auto m = mapping::build_mapping(ict.mesh, ict.landmarks, ict.mesh, as_points, o, nullptr, nullptr);
  ASSERT_TRUE(m.ok()) << m.status().message();
  EXPECT_TRUE(m->landmark_target_vertex.empty());
}

// The default carry (the landmarks' thin-plate spline) against the paper's super-triangle maps on
// the same ground truth: it must find the points nearer their true places (measured: mean 3.86
// against 7.12 mm over all vertices of the remeshed person).
TEST(BuildMapping, ThinPlateCarryBeatsSuperTriangles) {
  const LandmarkedMesh& ict = ict_neutral();
  const Person& person = remeshed_person();
  const mapping::Remeshed& re = person.remeshed;
  const MatrixX3f truth = mapping::surface_points(ict.mesh, re.true_triangle, re.true_bary);
  double mean[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    mapping::MappingOptions o;
    o.carry = k == 0 ? mapping::Carry::kThinPlate : mapping::Carry::kSuperTriangles;
    auto m = mapping::build_mapping(ict.mesh, ict.landmarks, re.mesh, person.landmarks, o, nullptr, nullptr);
    ASSERT_TRUE(m.ok()) << m.status().message();
    const MatrixX3f p = mapping::mapped_positions(*m, ict.mesh);
    mean[k] = 10 * (p - truth).rowwise().norm().mean();
  }
  std::printf("mean distance to the true place: thin-plate %.2f mm, super-triangles %.2f mm\n", mean[0], mean[1]);
  EXPECT_LT(mean[0], mean[1]);
}

// The region fallback (MappingOptions::region_fallback) on the same ground truth: points whose
// region's source triangles do not reach their place (the sides of the jaw) take the nearest
// triangle of their class instead of a region's corner. Without it some points land over 20 mm
// from their true place; with it the far tail shrinks and the mean falls.
// The person and sampling of `facexfer evaluate --protocol groundtruth` (person-5k-face): the
// identity pattern 3, -3, 3, -3, -3 and the face alone (vertices 0-9408), whose narrower jaw
// shows the detours.
TEST(BuildMapping, RegionFallbackMendsDetours) {
  const LandmarkedMesh& ict = ict_neutral();
  auto far_person = mapping::make_ict_person(data_path("ict-facekit"), {3, -3, 3, -3, -3});
  ASSERT_TRUE(far_person.ok()) << far_person.status().message();
  std::vector<char> keep(static_cast<size_t>(far_person->neutral.num_faces()), 0);
  for (Eigen::Index t = 0; t < far_person->neutral.num_faces(); ++t)
    keep[t] = far_person->neutral.F.row(t).maxCoeff() < 9409;
  auto remeshed = mapping::remesh_by_rays(far_person->neutral, keep, {});
  ASSERT_TRUE(remeshed.ok()) << remeshed.status().message();
  const mapping::Remeshed& re = *remeshed;
  const Landmarks landmarks =
      mapping::landmarks_at(re.mesh, landmark_positions(far_person->neutral, far_person->landmarks));
  const MatrixX3f truth = mapping::surface_points(ict.mesh, re.true_triangle, re.true_bary);
  double mean[2] = {0, 0};
  int64_t far[2] = {0, 0}, taken[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    mapping::MappingOptions o;
    o.region_fallback = k == 1;
    MappingReport rep;
    auto m = mapping::build_mapping(ict.mesh, ict.landmarks, re.mesh, landmarks, o, nullptr, &rep);
    ASSERT_TRUE(m.ok()) << m.status().message();
    const MatrixX3f p = mapping::mapped_positions(*m, ict.mesh);
    const Eigen::VectorXf e = 10 * (p - truth).rowwise().norm();
    mean[k] = e.mean();
    far[k] = (e.array() > 20.0f).count();
    taken[k] = rep.target_by_fallback;
  }
  std::printf("mean distance to the true place: %.2f mm without the fallback, %.2f mm with it; points > 20 mm "
              "off: %lld, %lld; points that took the fallback: %lld\n",
              mean[0], mean[1], (long long)far[0], (long long)far[1], (long long)taken[1]);
  EXPECT_EQ(taken[0], 0);
  EXPECT_GT(taken[1], 0);
  EXPECT_LT(mean[1], mean[0]);
  EXPECT_LT(far[1], far[0]);
}

// The ground truth across topology: a new ICT person (identity modes 000-004 at +-2), its skin
// (face, head and neck: vertices 0-11247) resampled by rays to another topology and resolution,
// each new vertex with its true place on the ICT topology. Mapping the generic ICT head onto it
// must find each point near its true place on the generic head.
TEST(BuildMapping, GroundTruthRemeshedPerson) {
  const LandmarkedMesh& ict = ict_neutral();
  const Person& person = remeshed_person();
  ASSERT_GT(person.remeshed.mesh.num_vertices(), 0);
  double shift = 0;
  for (Eigen::Index v = 0; v < 11248; ++v) shift += (person.rig.neutral.V.row(v) - ict.mesh.V.row(v)).norm();
  std::printf("person: mean distance from the generic head %.1f mm\n", 10 * shift / 11248);
  const mapping::Remeshed* re = &person.remeshed;
  // FACEXFER_MAPPING_EXPORT=DIR writes the remeshed person (remeshed_person.obj + its
  // .landmarks.json) for `facexfer map` runs outside the tests.
  if (const char* dir = std::getenv("FACEXFER_MAPPING_EXPORT"); dir && *dir) {
    const std::filesystem::path d(dir);
    EXPECT_TRUE(io::write_obj(re->mesh, d / "remeshed_person.obj").ok());
    EXPECT_TRUE(io::write_landmarks_json(person.landmarks, d / "remeshed_person.landmarks.json").ok());
  }
  const CachedMapping& c = cpu_mapping("remeshed-person", re->mesh, person.landmarks);
  const MappingReport& report = c.report;
  const Mapping* m = &c.mapping;
  std::printf("remeshed person: %lld vertices, %lld triangles\n%s", (long long)re->mesh.num_vertices(),
              (long long)re->mesh.num_faces(), report.format(false).c_str());
  const MatrixX3f truth = mapping::surface_points(ict.mesh, re->true_triangle, re->true_bary);
  const MatrixX3f found = mapping::mapped_positions(*m, ict.mesh);
  std::vector<double> err(static_cast<size_t>(truth.rows()));
  for (Eigen::Index v = 0; v < truth.rows(); ++v) err[v] = 10 * (found.row(v) - truth.row(v)).norm();
  struct Stats {
    double mean, p50, p95, max;
  };
  auto stats = [](std::vector<double> e) {
    std::sort(e.begin(), e.end());
    double mean = 0;
    for (double x : e) mean += x;
    return Stats{mean / double(e.size()), e[e.size() / 2], e[e.size() * 95 / 100], e.back()};
  };
  std::vector<double> face_err, outside_err, baseline;
  for (size_t v = 0; v < err.size(); ++v)
    (report.detail.target_classified[v] >= 0 ? face_err : outside_err).push_back(err[v]);
  const Stats all = stats(err), face = stats(face_err), outside = stats(outside_err);
  std::printf("error vs truth (mm), all %zu: mean %.2f, median %.2f, p95 %.2f, max %.2f\n", err.size(), all.mean,
              all.p50, all.p95, all.max);
  std::printf("  inside the super-triangles (%zu): mean %.2f, median %.2f, p95 %.2f, max %.2f\n", face_err.size(),
              face.mean, face.p50, face.p95, face.max);
  std::printf("  outside (%zu): mean %.2f, median %.2f, p95 %.2f, max %.2f\n", outside_err.size(), outside.mean,
              outside.p50, outside.p95, outside.max);
  // Stated bounds (measured: face mean 2.0, p95 5.9; all mean 7.5, p95 19.9, max 55 mm, for a
  // person 12 mm from the generic head). Outside the super-triangles (scalp, neck) only the
  // canonical similarity carries the points, hence the looser bound.
  EXPECT_LT(face.mean, 3.0);
  EXPECT_LT(face.p95, 8.0);
  EXPECT_LT(all.mean, 10.0);
  EXPECT_LT(all.p95, 25.0);
  EXPECT_LT(all.max, 70.0);
}

// The remesh's truth inverted (what the double transfer's oracle runs on the way back). Sound:
// every covered vertex of the person's head has a place on the remesh whose true place comes back
// within the reach of its image. Complete: a "resampling" that keeps ICT's own face triangles
// (each vertex's truth: itself) gives every face vertex back exactly. What the rays could not
// see (the inside of the mouth, the eyeballs) the coverage printed leaves out.
TEST(BuildMapping, RemeshTruthInverts) {
  const Person& person = remeshed_person();
  const mapping::Remeshed& re = person.remeshed;
  ASSERT_GT(re.mesh.num_vertices(), 0);
  const Mesh& head = person.rig.neutral;
  const float relative = 0.1f;  // as the double transfer's oracle runs it
  const mapping::TruthInverse inv = mapping::invert_truth(head, re.mesh, re.true_triangle, re.true_bary, relative);
  ASSERT_EQ(inv.triangle.size(), size_t(head.num_vertices()));
  const MatrixX3f image = mapping::surface_points(head, re.true_triangle, re.true_bary);
  int64_t covered = 0, skin = 0, skin_covered = 0;
  double worst = 0;  // of the return's distance over the image's reach
  for (Eigen::Index v = 0; v < head.num_vertices(); ++v) {
    const int32_t t = inv.triangle[size_t(v)];
    skin += v < 11248;
    if (t < 0) continue;
    ++covered;
    skin_covered += v < 11248;
    ASSERT_LT(t, re.mesh.num_faces());
    const Eigen::Vector3f b = inv.bary.row(v);
    EXPECT_NEAR(b.sum(), 1.0f, 1e-5f);
    EXPECT_GE(b.minCoeff(), 0.0f);
    Eigen::Vector3f back = Eigen::Vector3f::Zero();
    float longest = 0;
    for (int k = 0; k < 3; ++k) {
      back += b(k) * image.row(re.mesh.F(t, k)).transpose();
      longest = std::max(longest, (image.row(re.mesh.F(t, k)) - image.row(re.mesh.F(t, (k + 1) % 3))).norm());
    }
    worst = std::max(worst, double((back - head.V.row(v).transpose()).norm() / (relative * longest)));
  }
  std::printf("truth inverse: %lld of %lld head vertices covered (skin 0-11247: %lld of %lld); worst return %.3f of "
              "the reach\n",
              (long long)covered, (long long)head.num_vertices(), (long long)skin_covered, (long long)skin, worst);
  EXPECT_EQ(covered, inv.covered);
  EXPECT_LE(worst, 1.0001);

  // A remesh vertex without a place (triangle -1, as a mapping may have) and one torn off to the
  // far side of the head: no head vertex takes a triangle at either.
  std::vector<int32_t> tt = re.true_triangle;
  const int32_t lost = re.mesh.F(re.mesh.num_faces() / 2, 0), torn = re.mesh.F(re.mesh.num_faces() / 3, 0);
  tt[size_t(lost)] = -1;
  int32_t far = 0;  // the head triangle farthest from the torn vertex's true place
  for (int32_t t = 0; t < head.num_faces(); ++t)
    if ((head.V.row(head.F(t, 0)) - image.row(torn)).norm() > (head.V.row(head.F(far, 0)) - image.row(torn)).norm())
      far = t;
  tt[size_t(torn)] = far;
  double mean_edge = 0;
  for (Eigen::Index f = 0; f < re.mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k)
      mean_edge += (image.row(re.mesh.F(f, k)) - image.row(re.mesh.F(f, (k + 1) % 3))).norm() / (3.0 * re.mesh.num_faces());
  ASSERT_GT((head.V.row(head.F(far, 0)) - image.row(torn)).norm(), 17 * mean_edge);  // a tear by the rule
  const mapping::TruthInverse holed = mapping::invert_truth(head, re.mesh, tt, re.true_bary, relative);
  int64_t at_either = 0;
  for (int32_t t : holed.triangle)
    if (t >= 0)
      for (int k = 0; k < 3; ++k) at_either += re.mesh.F(t, k) == lost || re.mesh.F(t, k) == torn;
  EXPECT_EQ(at_either, 0);
  EXPECT_GT(holed.covered, inv.covered - 100);

  // ICT's face part as its own resampling.
  Mesh face;
  face.V = head.V;
  std::vector<int32_t> kept;
  for (Eigen::Index t = 0; t < head.num_faces(); ++t)
    if (head.F.row(t).maxCoeff() < 9409) kept.push_back(int32_t(t));
  face.F.resize(Eigen::Index(kept.size()), 3);
  std::vector<int32_t> own_triangle(size_t(head.num_vertices()), 0);
  MatrixX3f own_bary = MatrixX3f::Zero(head.num_vertices(), 3);
  own_bary.col(0).setOnes();  // vertices in no kept triangle: a placeholder no face reads
  std::vector<char> in_face(size_t(head.num_vertices()), 0);
  for (size_t f = 0; f < kept.size(); ++f) {
    face.F.row(Eigen::Index(f)) = head.F.row(kept[f]);
    for (int k = 0; k < 3; ++k) {
      const int32_t v = head.F(kept[f], k);
      in_face[size_t(v)] = 1;
      own_triangle[size_t(v)] = kept[f];
      own_bary.row(v).setZero();
      own_bary(v, k) = 1;
    }
  }
  const mapping::TruthInverse self = mapping::invert_truth(head, face, own_triangle, own_bary, relative);
  int64_t face_vertices = 0, missed = 0;
  double off = 0;
  for (Eigen::Index v = 0; v < head.num_vertices(); ++v) {
    if (!in_face[size_t(v)]) continue;
    ++face_vertices;
    const int32_t t = self.triangle[size_t(v)];
    if (t < 0) {
      ++missed;
      continue;
    }
    Eigen::Vector3f q = Eigen::Vector3f::Zero();
    for (int k = 0; k < 3; ++k) q += self.bary(v, k) * face.V.row(face.F(t, k)).transpose();
    off = std::max(off, double((q - head.V.row(v).transpose()).norm()));
  }
  std::printf("ICT's face part as its own resampling: %lld of %lld vertices missed, worst offset %.2e cm\n",
              (long long)missed, (long long)face_vertices, off);
  EXPECT_EQ(face_vertices, 9409);
  EXPECT_EQ(missed, 0);
  EXPECT_LT(off, 1e-5);
}

// GPU (kernels) against the CPU reference, whole pipeline, ICT onto each target: classify and KNN
// labels and source triangle ids identical; barycentrics and offsets within 1e-4 (the divisions of
// the closest point and of the barycentrics are not correctly rounded on every GPU).
TEST_F(BuildMappingTest, GpuMatchesCpuOnEveryTarget) {
  const LandmarkedMesh& ict = ict_neutral();
  for (const Target& t : all_targets()) {
    const CachedMapping& cpu = cpu_mapping(t.name, *t.mesh, *t.landmarks);
    MappingOptions opt;
    opt.keep_detail = true;
    MappingReport gr;
    auto gpu = build_mapping(ict.mesh, ict.landmarks, *t.mesh, *t.landmarks, opt, &device(), &gr);
    ASSERT_TRUE(gpu.ok()) << t.name << ": " << gpu.status().message();
    const MappingDetail& dc = cpu.report.detail;
    const MappingDetail& dg = gr.detail;
    EXPECT_EQ(dc.target_classified, dg.target_classified) << t.name;
    EXPECT_EQ(dc.source_classified, dg.source_classified) << t.name;
    EXPECT_EQ(dc.target_labels, dg.target_labels) << t.name;
    EXPECT_EQ(dc.source_labels, dg.source_labels) << t.name;
    int64_t tri_diff = 0;
    double max_b = 0, sum_b = 0, max_o = 0, sum_o = 0, max_cb = 0;
    for (size_t i = 0; i < cpu.mapping.source_triangle.size(); ++i) {
      if (cpu.mapping.source_triangle[i] != gpu->source_triangle[i]) {
        ++tri_diff;
        continue;
      }
      const double eb = (cpu.mapping.bary.row(i) - gpu->bary.row(i)).cwiseAbs().maxCoeff();
      const double eo = std::abs(cpu.mapping.offset[i] - gpu->offset[i]);
      max_b = std::max(max_b, eb);
      sum_b += eb;
      max_o = std::max(max_o, eo);
      sum_o += eo;
      max_cb = std::max(max_cb, double((dc.target_classify_bary.row(i) - dg.target_classify_bary.row(i)).cwiseAbs().maxCoeff()));
    }
    const double n = double(cpu.mapping.source_triangle.size());
    std::printf("%s: %zu points, triangle ids differ at %lld; bary |GPU-CPU| max %.2e mean %.2e; offset max %.2e "
                "mean %.2e; classify bary max %.2e; times CPU %.0f ms, GPU %.0f ms\n",
                t.name.c_str(), cpu.mapping.source_triangle.size(), (long long)tri_diff, max_b, sum_b / n, max_o,
                sum_o / n, max_cb, cpu.report.total_ms, gr.total_ms);
    EXPECT_EQ(tri_diff, 0) << t.name;
    EXPECT_LT(max_b, 1e-4) << t.name;
    EXPECT_LT(max_o, 1e-4) << t.name;
    EXPECT_LT(max_cb, 1e-5) << t.name;
    EXPECT_EQ(cpu.mapping.region, gpu->region) << t.name;
    EXPECT_EQ(cpu.mapping.landmark_target_vertex, gpu->landmark_target_vertex) << t.name;
  }
}

// Distance from p to the polyline through `chain` (landmark positions).
double polyline_distance(const Eigen::Vector3f& p, const MatrixX3f& lm, std::initializer_list<int> chain) {
  double best = 1e30;
  const std::vector<int> c(chain);
  for (size_t k = 0; k + 1 < c.size(); ++k) {
    const Eigen::Vector3f a = lm.row(c[k]), b = lm.row(c[k + 1]);
    const float len2 = (b - a).squaredNorm();
    const float u = len2 > 0 ? std::clamp((p - a).dot(b - a) / len2, 0.0f, 1.0f) : 0.0f;
    best = std::min(best, double((a + u * (b - a) - p).norm()));
  }
  return best;
}

// Which side of an opening a point is on, by its distance to the two sides' landmark polylines:
// +1 upper, -1 lower, 0 too close to call (within `margin` of equal).
int side(const Eigen::Vector3f& p, const MatrixX3f& lm, bool lips, double margin) {
  double up, down;
  if (lips) {
    up = std::min(polyline_distance(p, lm, {48, 49, 50, 51, 52, 53, 54}), polyline_distance(p, lm, {60, 61, 62, 63, 64}));
    down = std::min(polyline_distance(p, lm, {54, 55, 56, 57, 58, 59, 48}),
                    polyline_distance(p, lm, {64, 65, 66, 67, 60}));
  } else {
    up = std::min(polyline_distance(p, lm, {36, 37, 38, 39}), polyline_distance(p, lm, {42, 43, 44, 45}));
    down = std::min(polyline_distance(p, lm, {39, 40, 41, 36}), polyline_distance(p, lm, {45, 46, 47, 42}));
  }
  if (up + margin < down) return 1;
  if (down + margin < up) return -1;
  return 0;
}

// Upper-lid and upper-lip target points land on the source's upper lid and lip, lower on lower,
// on every human target with landmarks. A target vertex is tested when it lies in a lip (lid)
// super-triangle, in the landmarked component, and clearly on one side on its own mesh (its
// distance to one side's landmark polyline is smaller by 10 % of the mouth width / eye width);
// its foot point on the source must be on the same side there (by any margin). On the remeshed
// person the side is the true place's, on the source.
TEST(BuildMapping, OpeningsKeepTheirSide) {
  const LandmarkedMesh& ict = ict_neutral();
  const MatrixX3f slm = landmark_positions(ict.mesh, ict.landmarks);
  const double src_mouth = (slm.row(54) - slm.row(48)).norm(), src_eye = (slm.row(45) - slm.row(42)).norm();
  for (const Target& t : all_targets()) {
    const CachedMapping& c = cpu_mapping(t.name, *t.mesh, *t.landmarks);
    const MatrixX3f tlm = landmark_positions(*t.mesh, *t.landmarks);
    const double mouth = (tlm.row(54) - tlm.row(48)).norm(), eye = (tlm.row(45) - tlm.row(42)).norm();
    const MatrixX3f feet = mapping::mapped_positions(c.mapping, ict.mesh);
    MatrixX3f truth;
    if (t.name == "remeshed-person")
      truth = mapping::surface_points(ict.mesh, remeshed_person().remeshed.true_triangle,
                                      remeshed_person().remeshed.true_bary);
    int tested[2] = {0, 0}, wrong[2] = {0, 0};
    for (Eigen::Index v = 0; v < t.mesh->num_vertices(); ++v) {
      const int r = c.report.detail.target_classified[v];
      if (r < 0 || c.report.detail.target_class[v] != 0) continue;
      for (int lips = 0; lips < 2; ++lips) {
        const int region_side = lips ? mapping::lip_side(r) : mapping::lid_side(r);
        if (region_side == 0) continue;
        // The remeshed person knows each vertex's true place: its side there is the truth.
        const int own = t.name == "remeshed-person"
                            ? side(truth.row(v), slm, lips, 0.1 * (lips ? src_mouth : src_eye))
                            : side(t.mesh->V.row(v), tlm, lips, 0.1 * (lips ? mouth : eye));
        if (own == 0) continue;
        ++tested[lips];
        const int landed = side(feet.row(v), slm, lips, 0.0);
        if (landed != own) {
          ++wrong[lips];
          if (wrong[lips] <= 3)
            std::printf("  %s vertex %lld (%s %s, region %d) landed on the other side, %.2f mm from "
                        "its true place\n", t.name.c_str(), (long long)v, own > 0 ? "upper" : "lower", lips ? "lip" : "lid",
                        r, 10 * (truth.rows() ? (feet.row(v) - truth.row(v)).norm() : -0.1));
        }
      }
    }
    std::printf("%s: lips %d tested, %d on the wrong side; lids %d tested, %d wrong\n", t.name.c_str(), tested[1],
                wrong[1], tested[0], wrong[0]);
    // The issue asks this of every human target. The fox's cartoon mouth is a wide-open smile
    // and its eyes separate black pieces; its hand-placed landmarks give its side, which the
    // human source's closed mouth and lids need not share (measured: 66 of 504 lip points and 45
    // of 421 lid points on the other side). Printed, not asserted.
    if (t.name == "jeeliz-fox") continue;
    EXPECT_GT(tested[1], 3) << t.name;
    EXPECT_GT(tested[0], 3) << t.name;
    EXPECT_EQ(wrong[1], 0) << t.name;
    if (t.name == "remeshed-person") {
      // Known defect, measured 3 of 38: lower-lid points of the ray-sampled person (rays through
      // the eye opening sample the lids' rims at grazing angles) land ~9 mm off, on the upper
      // lid's side. Bounded here so that it cannot grow unnoticed; ICT and the shared meshes
      // must have none.
      EXPECT_LE(wrong[0], tested[0] / 10) << t.name;
    } else {
      EXPECT_EQ(wrong[0], 0) << t.name;
    }
  }
}

// "Any mesh binds": the remeshed person damaged every way a user's mesh can be: holes (deleted
// triangles), duplicated vertices (seams), a non-manifold fin, flipped triangles, degenerate
// triangles, a stray component without landmarks, an isolated vertex, and concave n-gons (read
// back from OBJ, fan-split). The mapping must succeed, label every vertex, and keep the original
// vertices where the clean mapping put them.
TEST(BuildMapping, AnyMeshBinds) {
  const Person& person = remeshed_person();
  const Mesh& clean = person.remeshed.mesh;
  ASSERT_GT(clean.num_vertices(), 0);
  const Eigen::Index nv = clean.num_vertices();
  std::vector<Eigen::RowVector3f> V;
  for (Eigen::Index v = 0; v < nv; ++v) V.push_back(clean.V.row(v));
  std::vector<Eigen::RowVector3i> F;
  for (Eigen::Index t = 0; t < clean.num_faces(); ++t) {
    if (t % 17 == 5) continue;  // a hole
    Eigen::RowVector3i f = clean.F.row(t);
    if (t % 13 == 7) {  // a duplicate of corner 0, used by this triangle only: a seam
      V.push_back(V[f(0)]);
      f(0) = static_cast<int32_t>(V.size() - 1);
    }
    if (t % 11 == 3) std::swap(f(1), f(2));  // flipped
    F.push_back(f);
  }
  const Eigen::RowVector3i e = clean.F.row(100);  // a fin on the edge of triangle 100
  V.push_back(0.5f * (V[e(0)] + V[e(1)]) + Eigen::RowVector3f(0, 0, 0.5f));
  F.push_back({e(0), e(1), static_cast<int32_t>(V.size() - 1)});
  F.push_back({e(0), e(0), e(1)});  // degenerate: repeated corner
  V.push_back(V[e(0)] + Eigen::RowVector3f(1, 0, 0));
  V.push_back(V[e(0)] + Eigen::RowVector3f(2, 0, 0));
  F.push_back({e(0), static_cast<int32_t>(V.size() - 2), static_cast<int32_t>(V.size() - 1)});  // collinear
  // A stray copy of 40 triangles, 30 cm aside.
  std::map<int32_t, int32_t> copy;
  for (Eigen::Index t = 2000; t < 2040; ++t) {
    Eigen::RowVector3i f;
    for (int k = 0; k < 3; ++k) {
      const int32_t v = clean.F(t, k);
      if (!copy.count(v)) {
        copy[v] = static_cast<int32_t>(V.size());
        V.push_back(V[v] + Eigen::RowVector3f(30, 0, 0));
      }
      f(k) = copy[v];
    }
    F.push_back(f);
  }
  V.push_back(Eigen::RowVector3f(0, 50, 0));  // an isolated vertex
  Mesh damaged;
  damaged.V.resize(static_cast<Eigen::Index>(V.size()), 3);
  for (size_t v = 0; v < V.size(); ++v) damaged.V.row(static_cast<Eigen::Index>(v)) = V[v];
  damaged.F.resize(static_cast<Eigen::Index>(F.size()), 3);
  for (size_t t = 0; t < F.size(); ++t) damaged.F.row(static_cast<Eigen::Index>(t)) = F[t];
  damaged.face_polygon.resize(F.size());
  for (size_t t = 0; t < F.size(); ++t) damaged.face_polygon[t] = static_cast<int32_t>(t);
  damaged.polygon_sizes.assign(F.size(), 3);
  // Concave n-gons through OBJ: an L-shaped hexagon and a pentagon over existing vertices.
  std::string obj = io::format_obj(damaged);
  auto id = [](int32_t v) { return std::to_string(v + 1); };
  const Eigen::RowVector3i g = clean.F.row(3000), h = clean.F.row(3001), k2 = clean.F.row(2500);
  obj += "f " + id(g(0)) + " " + id(g(1)) + " " + id(g(2)) + " " + id(h(1)) + " " + id(h(2)) + " " + id(h(0)) + "\n";
  obj += "f " + id(k2(0)) + " " + id(k2(2)) + " " + id(k2(1)) + " " + id(g(0)) + " " + id(h(2)) + "\n";
  auto parsed = io::parse_obj(obj, "damaged.obj");
  ASSERT_TRUE(parsed.ok()) << parsed.status().message();
  const Mesh& mesh = *parsed;
  int32_t components = 0;
  connected_components(mesh, &components);
  std::printf("damaged: %lld vertices, %lld triangles, %d components\n", (long long)mesh.num_vertices(),
              (long long)mesh.num_faces(), components);
  const Landmarks lm = mapping::landmarks_at(mesh, landmark_positions(person.rig.neutral, person.rig.landmarks));
  const LandmarkedMesh& ict = ict_neutral();
  MappingReport report;
  auto m = build_mapping(ict.mesh, ict.landmarks, mesh, lm, {}, nullptr, &report);
  ASSERT_TRUE(m.ok()) << m.status().message();
  std::printf("%s", report.format(false).c_str());
  EXPECT_EQ(report.target_inner, static_cast<int64_t>(copy.size()));  // the stray copy only
  for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v) {
    ASSERT_GE(m->region[v], 0) << v;
    ASSERT_GE(m->source_triangle[v], 0) << v;
    ASSERT_LT(m->source_triangle[v], ict.mesh.num_faces()) << v;
    ASSERT_TRUE(m->bary.row(v).allFinite()) << v;
    ASSERT_NEAR(m->bary.row(v).sum(), 1.0f, 1e-4) << v;
  }
  // The original vertices against the clean mapping.
  const CachedMapping& c = cpu_mapping("remeshed-person", clean, person.landmarks);
  const MatrixX3f a = mapping::mapped_positions(c.mapping, ict.mesh), b = mapping::mapped_positions(*m, ict.mesh);
  std::vector<double> d;
  for (Eigen::Index v = 0; v < nv; ++v) d.push_back(10 * (a.row(v) - b.row(v)).norm());
  if (std::getenv("FACEXFER_DEBUG_MAPPING")) {
    MappingOptions o;
    o.keep_detail = true;
    MappingReport r2;
    auto m2 = build_mapping(ict.mesh, ict.landmarks, mesh, lm, o, nullptr, &r2);
    int shown = 0;
    for (Eigen::Index v = 0; v < nv && shown < 30; ++v)
      if (d[v] > 10) {
        ++shown;
        std::printf("v %lld moved %.1f: classified %d/%d label %d/%d blend %.2f/%.2f n %.2f %.2f %.2f / %.2f %.2f %.2f dist %.2f/%.2f\n",
                    (long long)v, d[v], c.report.detail.target_classified[v], r2.detail.target_classified[v],
                    c.report.detail.target_labels[v], r2.detail.target_labels[v], c.report.detail.problem.blend[v],
                    r2.detail.problem.blend[v], c.report.detail.problem.normals(v, 0), c.report.detail.problem.normals(v, 1),
                    c.report.detail.problem.normals(v, 2), r2.detail.problem.normals(v, 0), r2.detail.problem.normals(v, 1),
                    r2.detail.problem.normals(v, 2), c.report.detail.projection.distance[v], r2.detail.projection.distance[v]);
      }
  }
  std::sort(d.begin(), d.end());
  std::printf("original vertices moved (mm): median %.3f, p95 %.3f, max %.2f\n", d[d.size() / 2],
              d[d.size() * 95 / 100], d.back());
  EXPECT_LT(d[d.size() / 2], 0.5);
  EXPECT_LT(d[d.size() * 95 / 100], 5.0);
}


// MappingOptions::lip_sides on a source with welded lips: the Jeeliz boy's closed mouth is one
// surface, its slit spanned by triangles with a corner on each lip. Mapped onto ICT FaceKit
// (lips apart), a lip point that lands on such a triangle must take its own lip's corners only;
// without the rule some do take the other lip's (the situation is real, not constructed), and
// the rule changes no other point's weights. The region fallback likewise keeps a lip point off
// triangles wholly on the other lip.
TEST(BuildMapping, LipPointsTakeTheirOwnLipsCornersOnly) {
  const LandmarkedMesh& ict = ict_neutral();
  const LandmarkedMesh* boy = landmarked_shared_mesh("jeeliz-boy");
  ASSERT_NE(boy, nullptr);
  Mapping maps[2];
  MappingReport reports[2];
  for (int k = 0; k < 2; ++k) {
    MappingOptions o;
    o.lip_sides = k == 0;
    o.keep_detail = true;
    auto m = build_mapping(boy->mesh, boy->landmarks, ict.mesh, ict.landmarks, o, nullptr, &reports[k]);
    ASSERT_TRUE(m.ok()) << m.status().message();
    maps[k] = std::move(*m);
  }
  const std::vector<int32_t>& source_labels = reports[0].detail.source_labels;
  // Points of a lip region with weight on a corner of the other lip.
  auto crossing = [&](const Mapping& m, int32_t v) {
    const int side = mapping::lip_side(m.region[v]);
    const int32_t t = m.source_triangle[v];
    if (side == 0 || t < 0) return false;
    bool other = false, own = false;
    for (int k = 0; k < 3; ++k) {
      const bool opposite = mapping::lip_side(source_labels[boy->mesh.F(t, k)]) == -side;
      other = other || (opposite && m.bary(v, k) > 0);
      own = own || !opposite;
    }
    return other && own;  // a triangle all on the other lip has nothing of its own to give
  };
  // Landmark vertices are left out: they keep their snap onto the source's landmark, which on a
  // welded mouth can be the other lip's (ICT's inner-lip landmarks onto the boy's one slit).
  std::vector<char> landmark(static_cast<size_t>(ict.mesh.num_vertices()), 0);
  for (int32_t v : maps[0].landmark_target_vertex) landmark[v] = 1;
  // A triangle wholly on the other lip from the point's region.
  auto wholly_other = [&](const Mapping& m, int32_t v) {
    const int side = mapping::lip_side(m.region[v]);
    const int32_t t = m.source_triangle[v];
    if (side == 0 || t < 0) return false;
    for (int k = 0; k < 3; ++k)
      if (mapping::lip_side(source_labels[boy->mesh.F(t, k)]) != -side) return false;
    return true;
  };
  int64_t crossing_off = 0, crossing_on = 0, changed = 0, moved = 0, moved_across = 0;
  for (int32_t v = 0; v < ict.mesh.num_vertices(); ++v) {
    if (landmark[v]) continue;
    crossing_on += crossing(maps[0], v);
    EXPECT_NEAR(maps[0].bary.row(v).sum(), 1.0f, 1e-5f) << v;
    EXPECT_GE(maps[0].bary.row(v).minCoeff(), 0.0f) << v;
    if (maps[0].source_triangle[v] != maps[1].source_triangle[v]) {
      // Only the region fallback picks another triangle, mostly where the pick without the rule
      // was across the mouth.
      ++moved;
      moved_across += wholly_other(maps[1], v);
      continue;
    }
    crossing_off += crossing(maps[1], v);
    changed += maps[0].bary.row(v) != maps[1].bary.row(v);
  }
  std::printf("ICT points on the boy's slit: %lld take the other lip without the rule, %lld with it (%lld changed); "
              "%lld on another triangle, %lld of them off one across the mouth\n",
              (long long)crossing_off, (long long)crossing_on, (long long)changed, (long long)moved,
              (long long)moved_across);
  EXPECT_GT(crossing_off, 100);
  EXPECT_EQ(crossing_on, 0);
  EXPECT_EQ(changed, crossing_off);  // those points and no other
  // The others (measured 7 of 137) lie where the fallback's side list, lacking the far lip,
  // changes which candidates the normal gate compares (ref::ProjectProblem::cos2); none of them
  // ends across the mouth (checked below).
  EXPECT_GT(moved_across, 0);
  EXPECT_LE(moved - moved_across, moved_across / 10);
  EXPECT_GE(reports[0].target_lip_sides_kept, changed);
  EXPECT_LE(reports[0].target_lip_sides_kept, changed + moved + kNumLandmarks);
  EXPECT_EQ(reports[1].target_lip_sides_kept, 0);
  // The classified points scan their region's list, which holds no triangle wholly on the other
  // lip, and then the region fallback: with the rule it cannot send them across the mouth either.
  auto across = [&](const Mapping& m, const MappingReport& r) {
    int64_t n = 0;
    for (int32_t v = 0; v < ict.mesh.num_vertices(); ++v)
      n += !landmark[v] && r.detail.target_classified[v] >= 0 && wholly_other(m, v);
    return n;
  };
  std::printf("classified lip points on a triangle wholly on the other lip: %lld without the rule, %lld with it\n",
              (long long)across(maps[1], reports[1]), (long long)across(maps[0], reports[0]));
  EXPECT_GT(across(maps[1], reports[1]), 0);
  EXPECT_EQ(across(maps[0], reports[0]), 0);
}

}  // namespace
}  // namespace facexfer::testing
