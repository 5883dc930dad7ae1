// transfer::cut_mouth (`facexfer transfer --cut-mouth`) on real meshes: the far ICT person's
// remeshed face, whose lips are one surface, and ICT FaceKit, whose mouth is open.
#include "host/transfer/mouth_cut.h"

#include <gtest/gtest.h>

#include <set>

#include <algorithm>
#include <array>
#include <cstdio>

#include "host/mesh/adjacency.h"
#include "host/transfer/quality.h"
#include "host/transfer/transfer_rig.h"
#include "tests/common/test_data.h"
#include "tests/transfer/far_person.h"
#include "tests/transfer/assets.h"

namespace facexfer {
namespace {

// Along the edges from landmark a's vertex to b's (a surface point's: the corner that weighs
// most, as the mapping takes it; after the cut the two are on either side of it at one place).
float along_edges(const Mesh& m, const Landmarks& l, int a, int b, float radius) {
  const std::vector<float> d = edge_path_distances(vertex_neighbors(m.F, m.num_vertices()), m.V,
                                                   {landmark_vertex(m, l.points[size_t(a)])}, radius);
  return d[size_t(landmark_vertex(m, l.points[size_t(b)]))];
}

// Edges whose two ends' displacements differ by more than `limit` (a stretch across the lips).
int64_t stretched_edges(const Mesh& m, const MatrixX3f& d, float limit) {
  int64_t n = 0;
  for (Eigen::Index t = 0; t < m.num_faces(); ++t)
    for (int k = 0; k < 3; ++k) n += (d.row(m.F(t, k)) - d.row(m.F(t, (k + 1) % 3))).norm() > limit;
  return n;
}

// The far person's face remeshed at ~5k vertices has one surface across the lips: the cut copies
// the lower lip's vertices along the inner lips, keeps every position, the UVs and the other
// vertices' ids, puts the inner-lip landmarks on it, and parts the lips (from 62 to 66 along
// the edges now runs round a corner). ICT FaceKit's jawOpen then stretches far fewer edges
// across the mouth (the rest lie towards the corners, where the remesh has holes and the lips
// move together).
TEST(MouthCut, OpensTheFarPersonsWeldedMouth) {
  const Rig& ict = testing::shared_rig("ict-facekit");
  auto target = testing::far_person(5000, false);
  ASSERT_TRUE(target.ok()) << target.status().message();
  const Mesh& mesh = target->rig.neutral;
  const Landmarks& lm = target->rig.landmarks;
  const float width = (landmark_position(mesh, lm.points[60]) - landmark_position(mesh, lm.points[64])).norm();
  const float before = along_edges(mesh, lm, 62, 66, 2 * width);

  auto cut = transfer::cut_mouth(mesh, lm);
  ASSERT_TRUE(cut.ok()) << cut.status().message();
  EXPECT_FALSE(cut->already_open);
  const Mesh& m = cut->mesh;
  const int64_t n = mesh.num_vertices();
  const auto extra = static_cast<int64_t>(cut->copied_from.size());
  std::printf("path %zu vertices, %lld copied, %zu left whole; 62 -> 66 along the edges %.1f mm before, %.1f after "
              "(mouth %.1f mm)\n",
              cut->path.size(), (long long)extra, cut->uncut.size(), 10 * before,
              10 * along_edges(m, cut->landmarks, 62, 66, 2 * width), 10 * width);
  EXPECT_GE(extra, 10);
  ASSERT_EQ(m.num_vertices(), n + extra);
  EXPECT_TRUE((m.V.topRows(n).array() == mesh.V.array()).all());
  for (int64_t k = 0; k < extra; ++k) EXPECT_TRUE((m.V.row(n + k).array() == mesh.V.row(cut->copied_from[k]).array()).all());
  ASSERT_EQ(m.num_faces(), mesh.num_faces());
  EXPECT_TRUE((m.FUV.array() == mesh.FUV.array()).all());
  EXPECT_TRUE(validate_landmarks(m, cut->landmarks, "cut").ok());
  for (int i = 0; i < kNumLandmarks; ++i) {
    const float moved = (landmark_position(m, cut->landmarks.points[size_t(i)]) - landmark_position(mesh, lm.points[size_t(i)])).norm();
    EXPECT_LT(moved, i >= 61 && i <= 67 && i != 64 ? 0.3f : 1e-6f) << "landmark " << i;  // cm
  }
  EXPECT_LT(before, 0.5f * width);
  EXPECT_GT(along_edges(m, cut->landmarks, 62, 66, 2 * width), 0.5f * width);

  transfer::TransferOptions o;
  o.shapes = {"jawOpen"};
  Rig welded, parted;
  welded.neutral = mesh;
  welded.landmarks = lm;
  parted.neutral = m;
  parted.landmarks = cut->landmarks;
  auto a = transfer::transfer_rig(ict, welded, o, nullptr);
  auto b = transfer::transfer_rig(ict, parted, o, nullptr);
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok()) << b.status().message();
  const int64_t sa = stretched_edges(mesh, a->rig.deltas[0], 1.0f), sb = stretched_edges(m, b->rig.deltas[0], 1.0f);
  std::printf("jawOpen: triangle edges stretched by more than 10 mm: %lld welded, %lld cut\n", (long long)sa,
              (long long)sb);
  EXPECT_GT(sa, 0);
  EXPECT_LT(2 * sb, sa);
}

// The same face in one piece per triangle (each triangle its own three vertices, the face's own
// vertices first), as a face-by-face export writes it: its lips are one surface once welded, the
// cut runs where it runs on the face itself, and the lips part exactly as the face's do (every
// triangle corner moves as the same corner of the cut face, in jawOpen and mouthClose). Before,
// the cut found no way along the pieces' edges.
TEST(MouthCut, CutsAFaceInPiecesAsTheFaceItself) {
  const Rig& ict = testing::shared_rig("ict-facekit");
  auto target = testing::far_person(5000, false);
  ASSERT_TRUE(target.ok()) << target.status().message();
  const Mesh& mesh = target->rig.neutral;
  const Landmarks& lm = target->rig.landmarks;
  Mesh pieces;
  pieces.F = mesh.F;
  std::vector<int32_t> original;
  std::vector<char> used(static_cast<size_t>(mesh.num_vertices()), 0);
  for (int32_t v = 0; v < mesh.num_vertices(); ++v) original.push_back(v);
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int32_t p = mesh.F(t, k);
      if (!used[size_t(p)]) {
        used[size_t(p)] = 1;
        continue;
      }
      pieces.F(t, k) = static_cast<int32_t>(original.size());
      original.push_back(p);
    }
  pieces.V.resize(static_cast<Eigen::Index>(original.size()), 3);
  for (size_t v = 0; v < original.size(); ++v) pieces.V.row(Eigen::Index(v)) = mesh.V.row(original[v]);
  for (SurfacePoint& p : Landmarks(lm).points) ASSERT_LT(p.vertex, 0);  // surface points: the same triangles
  // Given as surface points (the same triangles in both), and as vertices (the face's own
  // vertices come first in the pieces too).
  Landmarks as_vertices = lm;
  for (SurfacePoint& p : as_vertices.points) p = SurfacePoint{landmark_vertex(mesh, p), -1, Eigen::Vector3f::Zero()};
  for (const Landmarks* given : std::vector<const Landmarks*>{&lm, &as_vertices}) {
  SCOPED_TRACE(given == &lm ? "surface landmarks" : "vertex landmarks");
  const Landmarks& plm = *given;
  EXPECT_FALSE(transfer::lips_parted(pieces, plm));
  auto a = transfer::cut_mouth(mesh, plm);
  auto b = transfer::cut_mouth(pieces, plm);
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_FALSE(b->already_open);
  EXPECT_EQ(b->path.size(), a->path.size());
  EXPECT_FALSE(b->lower_side.empty());
  transfer::TransferOptions o;
  o.shapes = {"jawOpen", "mouthClose"};
  Rig ra, rb;
  ra.neutral = a->mesh;
  ra.landmarks = a->landmarks;
  rb.neutral = b->mesh;
  rb.landmarks = b->landmarks;
  o.mapping.weld_apart = a->lower_side;
  auto ta = transfer::transfer_rig(ict, ra, o, nullptr);
  o.mapping.weld_apart = b->lower_side;
  auto tb = transfer::transfer_rig(ict, rb, o, nullptr);
  ASSERT_TRUE(ta.ok()) << ta.status().message();
  ASSERT_TRUE(tb.ok()) << tb.status().message();
  for (size_t s = 0; s < o.shapes.size(); ++s) {
    double worst = 0;
    for (Eigen::Index t = 0; t < mesh.F.rows(); ++t)
      for (int k = 0; k < 3; ++k)
        worst = std::max(worst, double((ta->rig.deltas[s].row(a->mesh.F(t, k)) - tb->rig.deltas[s].row(b->mesh.F(t, k)))
                                           .cwiseAbs()
                                           .maxCoeff()));
    // Float rounding apart: the pieces' welded vertices are numbered otherwise than the cut
    // face's (its lower side is the pieces' own vertices, not copies appended last), so sums over
    // them run in another order (measured 6e-8 of 3.5 cm, one float step, with surface landmarks
    // and with vertex landmarks; the surface landmarks had given the same bits under the turn of
    // landmarks 17-47).
    const double largest = ta->rig.deltas[s].cwiseAbs().maxCoeff();
    EXPECT_LE(worst, 1e-6 * largest) << o.shapes[s];
  }
  // The inner-lip landmarks sit on their own lip's side of the cut.
  const std::set<int32_t> lower(b->lower_side.begin(), b->lower_side.end());
  for (int i : {61, 62, 63, 65, 66, 67}) {
    const int32_t v = landmark_vertex(b->mesh, b->landmarks.points[size_t(i)]);
    EXPECT_EQ(lower.count(v) == 1, i >= 65) << "landmark " << i;
  }
  // Without weld_apart the lower side would weld back onto the upper one: the lips would not part.
  o.mapping.weld_apart.clear();
  auto tc = transfer::transfer_rig(ict, rb, o, nullptr);
  ASSERT_TRUE(tc.ok());
  EXPECT_GT((tc->rig.deltas[0] - tb->rig.deltas[0]).cwiseAbs().maxCoeff(), 0.1f);
  }
}

// A mouth the mesh parts already (ICT FaceKit's lips join only at the corners) is left as it is.
TEST(MouthCut, LeavesAnOpenMouthAlone) {
  const Rig& ict = testing::shared_rig("ict-facekit");
  auto cut = transfer::cut_mouth(ict.neutral, ict.landmarks);
  ASSERT_TRUE(cut.ok()) << cut.status().message();
  EXPECT_TRUE(cut->already_open);
  EXPECT_TRUE(cut->copied_from.empty());
  EXPECT_EQ(cut->mesh.num_vertices(), ict.neutral.num_vertices());
  auto none = transfer::cut_mouth(ict.neutral, Landmarks{});
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("68 landmarks"), std::string::npos) << none.status().message();
}

// Whether the lips are parted is read from the lips, not from landmarks 62 and 66: the Jeeliz
// boy's two sit on the upper lip's rim (one vertex for both), yet its mesh parts the lips (from
// the upper lip to the lower one runs round a mouth corner), so it is open, and --cut-mouth
// leaves it alone (the old test, 62 -> 66 along the edges, took it for welded, and the cut then
// stretched more of jawOpen's edges than it saved: 569 -> 689 in session 13).
// MediaPipe's canonical face is one surface across the lips.
TEST(MouthCut, TellsPartedLipsByTheLipsNotByTheirInnerLandmarks) {
  const Rig boy = testing::rig_with_sidecar("jeeliz-boy", "jeeliz-boy.landmarks.json");
  ASSERT_EQ(boy.landmarks.points.size(), size_t(kNumLandmarks));
  const float width = (landmark_position(boy.neutral, boy.landmarks.points[60]) -
                       landmark_position(boy.neutral, boy.landmarks.points[64]))
                          .norm();
  const float inner = along_edges(boy.neutral, boy.landmarks, 62, 66, 2 * width);
  std::printf("Jeeliz boy: 62 -> 66 along the edges %.2f (mouth width %.2f)\n", inner, width);
  EXPECT_LT(inner, 0.1f * width);  // what fooled the old test
  EXPECT_TRUE(transfer::lips_parted(boy.neutral, boy.landmarks));
  auto cut = transfer::cut_mouth(boy.neutral, boy.landmarks);
  ASSERT_TRUE(cut.ok()) << cut.status().message();
  EXPECT_TRUE(cut->already_open);

  const Rig mediapipe = testing::rig_with_sidecar("mediapipe/canonical_face_model.obj", "mediapipe.landmarks.json");
  ASSERT_EQ(mediapipe.landmarks.points.size(), size_t(kNumLandmarks));
  EXPECT_FALSE(transfer::lips_parted(mediapipe.neutral, mediapipe.landmarks));
}

// Lee Perry-Smith with the landmarks `facexfer transfer` finds by itself (an untextured render,
// tests/data/landmarks/README.md): the inner lip points 61-67 all sit on the upper lip's fold,
// which dips below the slit, while the mesh parts the lips below them. The mapping then reads the
// lips' sides from the quarter-way seeds (mapping::lip_seeds), so the fold stays with the upper
// lip. jawOpen's edges whose ends' displacements differ by more than a quarter of its largest
// (the GLB `facexfer transfer` writes, read back): 44, the worst 0.67 of 0.74, with 66 as the
// lower lip's seed; 8 now, the worst 0.22 (this test counts 7 on the OBJ's own edges). The
// report does not measure gaps between landmarks on one lip (before: "lips left: the gap changes
// by 0.218, the source's by 0.554"), while the textured landmarks, which straddle the slit, keep
// their gaps measured.
TEST(MouthCut, LipSidesComeFromTheLipsWhereTheInnerLandmarksSitOnOne) {
  const std::string lps = "lee-perry-smith/LeePerrySmith.obj";
  const Rig found = testing::rig_with_sidecar(lps, "lee-perry-smith.untextured.landmarks.json");
  const Rig textured = testing::rig_with_sidecar(lps, "lee-perry-smith.landmarks.json");
  const Rig boy = testing::rig_with_sidecar("jeeliz-boy", "jeeliz-boy.landmarks.json");
  const Rig& ict = testing::shared_rig("ict-facekit");
  ASSERT_EQ(found.landmarks.points.size(), size_t(kNumLandmarks));
  ASSERT_EQ(textured.landmarks.points.size(), size_t(kNumLandmarks));
  using Pairs = std::array<bool, 3>;
  EXPECT_EQ(transfer::lip_pairs_on_one_lip(found.neutral, found.landmarks), (Pairs{true, true, true}));
  EXPECT_EQ(transfer::lip_pairs_on_one_lip(textured.neutral, textured.landmarks), (Pairs{false, false, false}));
  EXPECT_EQ(transfer::lip_pairs_on_one_lip(ict.neutral, ict.landmarks), (Pairs{false, false, false}));
  EXPECT_EQ(transfer::lip_pairs_on_one_lip(boy.neutral, boy.landmarks), (Pairs{true, true, false}));
  EXPECT_TRUE(transfer::lips_parted(found.neutral, found.landmarks));

  transfer::TransferOptions o;
  o.shapes = {"jawOpen"};
  for (const Rig* target : {&found, &textured}) {
    mapping::MappingReport report;
    auto m = mapping::build_mapping(ict, target->neutral, target->landmarks, o.mapping, nullptr, &report);
    ASSERT_TRUE(m.ok()) << m.status().message();
    auto r = transfer::transfer_rig(ict, *target, o, nullptr, &*m);
    ASSERT_TRUE(r.ok()) << r.status().message();
    const MatrixX3f& d = r->rig.deltas[0];
    const float limit = 0.25f * d.rowwise().norm().maxCoeff();
    int64_t stretched = 0;  // each edge once
    for (Eigen::Index t = 0; t < target->neutral.num_faces(); ++t)
      for (int k = 0; k < 3; ++k) {
        const int32_t a = target->neutral.F(t, k), b = target->neutral.F(t, (k + 1) % 3);
        stretched += a < b && (d.row(a) - d.row(b)).norm() > limit;
      }
    const transfer::ShapeQuality& q = r->quality.at(0);
    std::printf("%s landmarks: jawOpen stretches %lld edges by more than a quarter of its largest displacement; "
                "%lld lip vertices moved by the surface; lips middle %s\n",
                target == &found ? "found" : "textured", (long long)stretched,
                (long long)report.target_lip_sides_by_surface,
                q.gaps.at(5).measurable() ? "measured" : q.gaps.at(5).unmeasurable.c_str());
    EXPECT_LT(stretched, 20);
    for (const std::string& w : q.warnings) EXPECT_EQ(w.find("lips"), std::string::npos) << w;
    for (size_t k = 4; k < 7; ++k) EXPECT_EQ(q.gaps.at(k).measurable(), target == &textured) << q.gaps.at(k).name;
    if (target == &found) {
      EXPECT_GT(report.target_lip_sides_by_surface, 0);
      EXPECT_EQ(q.gaps.at(4).unmeasurable, transfer::kOnOneLip);
    }
  }
}

}  // namespace
}  // namespace facexfer
