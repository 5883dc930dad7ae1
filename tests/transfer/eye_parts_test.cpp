// Lids and the eyes behind them (host/transfer/eye_parts.h): which part is an eye's eyeball,
// how far a shape takes the lid behind it, and that the transfer brings the Jeeliz fox's lids
// back in front of its eye caps while ICT FaceKit onto itself keeps its own.
#include "host/transfer/eye_parts.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "host/transfer/quality.h"
#include "host/transfer/transfer_rig.h"
#include "tests/common/test_data.h"
#include "tests/transfer/assets.h"

namespace facexfer {
namespace {

// A face: the z = 1 plane over [-3, 3] x [-2, 2] on a 0.1 grid, with the 68 landmarks on its
// vertices (the right eye's six on a 1-wide eye around (-1, 0); the rest at (2.5, -1.5)). Behind
// the right eye (only) a sphere of radius 0.8 centred at (-1, 0, 0): its front at z = 0.8, the
// face 0.2 in front of it. `far_part`: also a small box 3 below the eye (a tooth, not an eye).
struct Face {
  Mesh mesh;
  Landmarks landmarks;
  int32_t sphere_first = 0;  // the sphere's vertices are [sphere_first, end)
};
Face face_with_an_eyeball(bool far_part = false) {
  Face f;
  const int nx = 61, ny = 41;
  std::vector<Eigen::Vector3f> V;
  std::vector<Eigen::Vector3i> F;
  auto at = [&](int i, int j) { return j * nx + i; };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) V.emplace_back(-3.0f + 0.1f * float(i), -2.0f + 0.1f * float(j), 1.0f);
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      F.emplace_back(at(i, j), at(i + 1, j), at(i + 1, j + 1));
      F.emplace_back(at(i, j), at(i + 1, j + 1), at(i, j + 1));
    }
  auto vertex_at = [&](float x, float y) { return at(int(std::lround((x + 3) / 0.1f)), int(std::lround((y + 2) / 0.1f))); };
  f.landmarks.points.resize(kNumLandmarks);
  for (auto& p : f.landmarks.points) p.vertex = vertex_at(2.5f, -1.5f);
  const float eye[6][2] = {{-1.5f, 0}, {-1.2f, 0.3f}, {-0.8f, 0.3f}, {-0.5f, 0}, {-0.8f, -0.3f}, {-1.2f, -0.3f}};
  for (int k = 0; k < 6; ++k) f.landmarks.points[size_t(36 + k)].vertex = vertex_at(eye[k][0], eye[k][1]);
  // The left eye (42-47) around (1, 0), with nothing behind it.
  for (int k = 0; k < 6; ++k) f.landmarks.points[size_t(42 + k)].vertex = vertex_at(-eye[(9 - k) % 6][0], eye[(9 - k) % 6][1]);
  f.sphere_first = int32_t(V.size());
  const int rings = 16, segments = 24;
  const int32_t base = int32_t(V.size());
  for (int r = 0; r <= rings; ++r) {
    const float th = float(M_PI) * float(r) / float(rings);
    for (int s = 0; s < segments; ++s) {
      const float ph = 2 * float(M_PI) * float(s) / float(segments);
      V.emplace_back(-1.0f + 0.8f * std::sin(th) * std::cos(ph), 0.8f * std::sin(th) * std::sin(ph), 0.8f * std::cos(th));
    }
  }
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const int32_t a = base + r * segments + s, b = base + r * segments + (s + 1) % segments;
      F.emplace_back(a, a + segments, b + segments);
      F.emplace_back(a, b + segments, b);
    }
  if (far_part) {
    const int32_t b = int32_t(V.size());
    for (float dx : {0.0f, 0.2f})
      for (float dy : {0.0f, 0.2f}) V.emplace_back(-1.0f + dx, -3.0f + dy, 0.5f);
    F.emplace_back(b, b + 1, b + 3);
    F.emplace_back(b, b + 3, b + 2);
  }
  f.mesh.V.resize(Eigen::Index(V.size()), 3);
  for (size_t i = 0; i < V.size(); ++i) f.mesh.V.row(Eigen::Index(i)) = V[i].transpose();
  f.mesh.F.resize(Eigen::Index(F.size()), 3);
  for (size_t i = 0; i < F.size(); ++i) f.mesh.F.row(Eigen::Index(i)) = F[i].transpose();
  return f;
}

TEST(EyeParts, ALidDrivenBehindTheEyeballIsMeasuredAndBroughtBackInFront) {
  const Face f = face_with_an_eyeball(/*far_part=*/true);
  const transfer::EyeParts eyes = transfer::find_eye_parts(f.mesh, f.landmarks);
  ASSERT_EQ(eyes.eyes.size(), 1u);  // the left eye has nothing behind it; the box is no eye
  const transfer::EyeParts::Eye& eye = eyes.eyes[0];
  EXPECT_STREQ(eye.name, "right eye");
  EXPECT_FLOAT_EQ(eye.width, 1.0f);
  EXPECT_EQ(eye.triangles.size(), size_t(2 * 16 * 24));
  for (int32_t t : eye.triangles) EXPECT_GE(f.mesh.F(t, 0), f.sphere_first);
  EXPECT_NEAR(eye.axes.row(2).z(), 1.0f, 1e-5f);  // out of the face: towards the plane
  ASSERT_FALSE(eye.lid.empty());
  for (int32_t v : eye.lid) EXPECT_LT(v, f.sphere_first);  // the face's vertices over the sphere

  const Eigen::Index n = f.mesh.V.rows();
  // The face pressed in to z = 0.5 within 0.5 of the eye's centre: 0.3 behind the sphere there.
  MatrixX3f pressed = MatrixX3f::Zero(n, 3);
  for (Eigen::Index v = 0; v < f.sphere_first; ++v)
    if ((f.mesh.V.row(v).head<2>() - Eigen::RowVector2f(-1, 0)).norm() < 0.5f) pressed(v, 2) = -0.5f;
  const transfer::LidDepth d = transfer::lid_depth(eye, f.mesh, pressed);
  EXPECT_GT(d.vertices, 50);
  EXPECT_NEAR(d.depth, 0.3, 0.01);
  // The sphere pushed forward through the face instead: 0.3 in front of it at its centre.
  MatrixX3f bulging = MatrixX3f::Zero(n, 3);
  for (Eigen::Index v = f.sphere_first; v < f.sphere_first + 17 * 24; ++v) bulging(v, 2) = 0.5f;
  EXPECT_NEAR(transfer::lid_depth(eye, f.mesh, bulging).depth, 0.3, 0.01);
  // Rounding-sized motion everywhere: nothing behind.
  MatrixX3f noise = MatrixX3f::Constant(n, 3, 1e-5f);
  EXPECT_EQ(transfer::lid_depth(eye, f.mesh, noise).vertices, 0);
  // A second sheet in front of the pressed one hides the sphere: nothing shows through.
  {
    Face two = face_with_an_eyeball();
    const Eigen::Index m = two.mesh.V.rows(), k = two.mesh.F.rows();
    two.mesh.V.conservativeResize(m + 4, 3);
    two.mesh.V.row(m) << -2, -1, 1.1f;
    two.mesh.V.row(m + 1) << 0, -1, 1.1f;
    two.mesh.V.row(m + 2) << 0, 1, 1.1f;
    two.mesh.V.row(m + 3) << -2, 1, 1.1f;
    two.mesh.F.conservativeResize(k + 2, 3);
    two.mesh.F.row(k) << int32_t(m), int32_t(m + 1), int32_t(m + 2);
    two.mesh.F.row(k + 1) << int32_t(m), int32_t(m + 2), int32_t(m + 3);
    // The sheet is a part with no landmark: give it one so that it is face, not an eye part.
    two.landmarks.points[0].vertex = int32_t(m);
    const transfer::EyeParts e2 = transfer::find_eye_parts(two.mesh, two.landmarks);
    ASSERT_EQ(e2.eyes.size(), 1u);
    MatrixX3f p2 = MatrixX3f::Zero(m + 4, 3);
    p2.topRows(n - 4) = pressed.topRows(n - 4);  // the sphere and the plane as before (no box here)
    EXPECT_EQ(transfer::lid_depth(e2.eyes[0], two.mesh, p2).vertices, 0);
  }

  // Brought back: with a source (here the same face) whose lid stays in front, every vertex that
  // showed the sphere ends 0.02 in front of it; with a source as deep, nothing moves.
  MatrixX3f fixed = pressed;
  const int64_t moved = transfer::keep_lids_in_front(eyes, f.mesh, eyes, f.mesh, MatrixX3f::Zero(n, 3), fixed);
  EXPECT_EQ(moved, d.vertices);
  EXPECT_EQ(transfer::lid_depth(eye, f.mesh, fixed).vertices, 0);
  for (int32_t v : eye.lid) {
    if (fixed(v, 2) == pressed(v, 2)) continue;
    const float x = f.mesh.V(v, 0) + 1, y = f.mesh.V(v, 1);
    const float front = std::sqrt(0.64f - x * x - y * y);  // the sphere's, up to its facets
    EXPECT_NEAR(f.mesh.V(v, 2) + fixed(v, 2), front + 0.02f, 0.02f) << "vertex " << v;
  }
  MatrixX3f as_deep = pressed;
  EXPECT_EQ(transfer::keep_lids_in_front(eyes, f.mesh, eyes, f.mesh, pressed, as_deep), 0);
  EXPECT_EQ(as_deep, pressed);
  // A source without an eyeball under that eye says nothing of how deep a lid may go.
  MatrixX3f unknown = pressed;
  EXPECT_EQ(transfer::keep_lids_in_front(eyes, f.mesh, transfer::EyeParts{}, f.mesh, MatrixX3f::Zero(n, 3), unknown), 0);
}

// eyeBlink_L/R of ICT FaceKit onto the Jeeliz fox, with and without TransferOptions::lids_in_front.
TEST(EyeParts, TheJeelizFoxsBlinksNoLongerShowItsEyeCapsThroughTheLid) {
  const Rig& ict = testing::shared_rig("ict-facekit");
  const Rig fox = testing::rig_with_sidecar("jeeliz-fox", "jeeliz-fox.landmarks.json");
  ASSERT_FALSE(fox.landmarks.empty());
  transfer::TransferOptions on;
  on.shapes = {"eyeBlink_L", "eyeBlink_R"};
  transfer::TransferOptions off = on;
  off.lids_in_front = false;
  auto a = transfer::transfer_rig(ict, fox, on, nullptr);
  ASSERT_TRUE(a.ok()) << a.status().message();
  auto b = transfer::transfer_rig(ict, fox, off, nullptr);
  ASSERT_TRUE(b.ok()) << b.status().message();
  ASSERT_EQ(a->target_eyes.eyes.size(), 2u);  // its eye caps
  ASSERT_EQ(a->source_eyes.eyes.size(), 2u);  // ICT FaceKit's eyeballs
  EXPECT_GT(a->lid_vertices_moved, 0);
  EXPECT_EQ(a->lid_shapes_moved, 2);
  EXPECT_EQ(b->lid_vertices_moved, 0);
  for (size_t s = 0; s < 2; ++s) {
    const transfer::ShapeQuality& with = a->quality[s];
    const transfer::ShapeQuality& without = b->quality[s];
    ASSERT_EQ(without.lids_behind.size(), 2u);
    double deepest = 0, now = 0;
    for (const auto& e : without.lids_behind) deepest = std::max(deepest, e.depth);
    for (const auto& e : with.lids_behind) now = std::max(now, e.depth);
    std::printf("Jeeliz fox %s: the lid %.3f eye widths behind its eye cap as carried, %.3f with the lids in front\n",
                with.name.c_str(), deepest, now);
    EXPECT_GT(deepest, 0.15);  // measured 0.20 and 0.20
    EXPECT_LT(now, 0.01);
    auto warned = [](const transfer::ShapeQuality& q) {
      for (const std::string& w : q.warnings)
        if (w.find("behind the eyeball") != std::string::npos) return true;
      return false;
    };
    EXPECT_TRUE(warned(without)) << without.name;
    EXPECT_FALSE(warned(with)) << with.name;
    // Only vertices around the lids moved (corners of the skin triangles in an eye's lid box),
    // and only out of the face.
    const MatrixX3f diff = a->rig.deltas[s] - b->rig.deltas[s];
    for (Eigen::Index v = 0; v < diff.rows(); ++v) {
      if (diff.row(v).isZero()) continue;
      bool around = false;
      for (const auto& eye : a->target_eyes.eyes) {
        bool corner = false;
        for (int32_t t : eye.skin_triangles)
          for (int k = 0; k < 3; ++k) corner = corner || fox.neutral.F(t, k) == int32_t(v);
        if (!corner) continue;
        around = true;
        EXPECT_GT(eye.axes.row(2).dot(diff.row(v).transpose()), 0) << "vertex " << v;
      }
      EXPECT_TRUE(around) << "vertex " << v;
    }
    // The closed lid moves out as one: the lower lid beside the moved upper lid moves with it, so
    // the lid pairs' gaps stay near the carried ones (moving the upper lid alone opened the outer
    // pairs from 1.10 to 1.48 / 1.62 mm, `facexfer evaluate --protocol openings`).
    ASSERT_EQ(with.gaps.size(), without.gaps.size());
    for (size_t g = 0; g < with.gaps.size(); ++g) {
      if (std::string(with.gaps[g].name).find("lid") == std::string::npos) continue;
      if (without.gaps[g].gap > 0.5 * without.gaps[g].neutral_gap) continue;  // the eye that stays open
      std::printf("  %s: gap %.3f carried, %.3f with the lids in front\n", with.gaps[g].name.c_str(),
                  without.gaps[g].gap, with.gaps[g].gap);
      EXPECT_LT(with.gaps[g].gap, 1.3 * without.gaps[g].gap) << with.name << " " << with.gaps[g].name;
    }
  }
}

TEST(EyeParts, OntoItsOwnNeutralICTFaceKitKeepsItsLidsAsItsArtistLeftThem) {
  // Its lids have a lining that passes behind its eyeball in some shapes (cheekRaiser_L: 0.096
  // eye widths), under the lid's outer skin, which hides it: nothing shows, nothing moves.
  const Rig& ict = testing::shared_rig("ict-facekit");
  transfer::TransferOptions o;
  o.shapes = {"cheekRaiser_L", "eyeBlink_L", "eyeLookDown_L"};
  auto a = transfer::transfer_rig(ict, ict, o, nullptr);
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_EQ(a->target_eyes.eyes.size(), 2u);
  EXPECT_EQ(a->lid_vertices_moved, 0);
  for (const transfer::ShapeQuality& q : a->quality) {
    for (const std::string& w : q.warnings) EXPECT_EQ(w.find("behind the eyeball"), std::string::npos) << w;
    ASSERT_EQ(q.lids_behind.size(), 2u) << q.name;
    for (const auto& e : q.lids_behind) {
      EXPECT_LT(e.depth, 0.01) << q.name << " " << e.eye;
      EXPECT_LT(e.source_depth, 0.01) << q.name << " " << e.eye;
    }
  }
}

}  // namespace
}  // namespace facexfer
