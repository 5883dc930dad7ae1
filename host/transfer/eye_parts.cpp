#include "host/transfer/eye_parts.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <string>
#include <utility>

#include "host/mapping/build_mapping.h"

namespace facexfer::transfer {

// The outermost of a set of triangles seen along z (eye coordinates: x across, y up, z out), on a
// uniform grid over their footprint: each cell lists the triangles whose box overlaps it.
class FrontSurface {
 public:
  explicit FrontSurface(std::vector<Eigen::Vector3f> corners) : c_(std::move(corners)) {
    const size_t n = c_.size() / 3;
    if (n == 0) return;
    lo_ = hi_ = c_[0].head<2>();
    for (const Eigen::Vector3f& p : c_) {
      lo_ = lo_.cwiseMin(p.head<2>());
      hi_ = hi_.cwiseMax(p.head<2>());
    }
    g_ = std::clamp(static_cast<int>(std::sqrt(double(n))), 4, 64);
    cell_ = (hi_ - lo_) / float(g_);
    if (!(cell_.x() > 0) || !(cell_.y() > 0)) return;  // a footprint of no area covers nothing
    // The cells' lists in one array (counted, then filled): this runs per shape and eye.
    std::vector<std::array<int, 4>> span(n);  // x0, x1, y0, y1
    tris_.resize(n);
    offsets_.assign(size_t(g_) * size_t(g_) + 1, 0);
    for (size_t t = 0; t < n; ++t) {
      Eigen::Vector2f a = c_[3 * t].head<2>(), b = a;
      for (int k = 1; k < 3; ++k) {
        a = a.cwiseMin(c_[3 * t + size_t(k)].head<2>());
        b = b.cwiseMax(c_[3 * t + size_t(k)].head<2>());
      }
      span[t] = {index(a.x(), 0), index(b.x(), 0), index(a.y(), 1), index(b.y(), 1)};
      // What each lookup needs, once: the box first (most of a cell's triangles miss the point).
      Tri& r = tris_[t];
      r.box = {a.x(), a.y(), b.x(), b.y()};
      const Eigen::Vector3f& p0 = c_[3 * t];
      r.e1x = double(c_[3 * t + 1].x()) - p0.x(), r.e1y = double(c_[3 * t + 1].y()) - p0.y();
      r.e2x = double(c_[3 * t + 2].x()) - p0.x(), r.e2y = double(c_[3 * t + 2].y()) - p0.y();
      r.det = r.e1x * r.e2y - r.e1y * r.e2x;
      r.edge_on = std::abs(r.det) <= 1e-12 * (r.e1x * r.e1x + r.e1y * r.e1y + r.e2x * r.e2x + r.e2y * r.e2y);
      for (int y = span[t][2]; y <= span[t][3]; ++y)
        for (int x = span[t][0]; x <= span[t][1]; ++x) ++offsets_[size_t(y) * size_t(g_) + size_t(x) + 1];
    }
    for (size_t i = 1; i < offsets_.size(); ++i) offsets_[i] += offsets_[i - 1];
    items_.resize(size_t(offsets_.back()));
    std::vector<int32_t> fill(offsets_.begin(), offsets_.end() - 1);
    for (size_t t = 0; t < n; ++t)
      for (int y = span[t][2]; y <= span[t][3]; ++y)
        for (int x = span[t][0]; x <= span[t][1]; ++x) items_[size_t(fill[size_t(y) * size_t(g_) + size_t(x)]++)] = int32_t(t);
  }

  // The largest z of the triangles over (x, y); false where none covers it.
  bool at(float x, float y, float* z) const {
    if (offsets_.empty() || x < lo_.x() || y < lo_.y() || x > hi_.x() || y > hi_.y()) return false;
    bool any = false;
    const size_t cell = size_t(index(y, 1)) * size_t(g_) + size_t(index(x, 0));
    for (int32_t i = offsets_[cell]; i < offsets_[cell + 1]; ++i) {
      const int32_t t = items_[size_t(i)];
      const Tri& r = tris_[size_t(t)];
      if (r.edge_on || x < r.box[0] || y < r.box[1] || x > r.box[2] || y > r.box[3]) continue;
      const Eigen::Vector3f& a = c_[3 * size_t(t)];
      const Eigen::Vector3f& b = c_[3 * size_t(t) + 1];
      const Eigen::Vector3f& c = c_[3 * size_t(t) + 2];
      const double px = double(x) - a.x(), py = double(y) - a.y();
      const double u = (px * r.e2y - py * r.e2x) / r.det, v = (r.e1x * py - r.e1y * px) / r.det;
      constexpr double kSlack = 1e-6;  // a point on a shared edge is on both triangles
      if (u < -kSlack || v < -kSlack || u + v > 1 + kSlack) continue;
      const float zt = static_cast<float>(a.z() + u * (double(b.z()) - a.z()) + v * (double(c.z()) - a.z()));
      *z = any ? std::max(*z, zt) : zt;
      any = true;
    }
    return any;
  }

 private:
  int index(float v, int axis) const {
    return std::clamp(static_cast<int>((v - lo_[axis]) / cell_[axis]), 0, g_ - 1);
  }
  struct Tri {
    std::array<float, 4> box;       // min x, min y, max x, max y
    double e1x, e1y, e2x, e2y, det;  // b - a, c - a across and up, and their determinant
    bool edge_on;                    // seen edge-on: covers nothing
  };
  std::vector<Eigen::Vector3f> c_;  // three corners per triangle
  std::vector<Tri> tris_;
  Eigen::Vector2f lo_ = Eigen::Vector2f::Zero(), hi_ = Eigen::Vector2f::Zero(), cell_ = Eigen::Vector2f::Zero();
  int g_ = 0;
  std::vector<int32_t> offsets_, items_;  // cell c's triangles: items_[offsets_[c] .. offsets_[c + 1])
};

namespace {

// The outermost of `triangles` (of `mesh`, in the eye's frame), every corner moved by `delta`
// (null: the neutral).
FrontSurface front_surface(const EyeParts::Eye& eye, const std::vector<int32_t>& triangles, const Mesh& mesh,
                           const MatrixX3f* delta) {
  std::vector<Eigen::Vector3f> corners;
  corners.reserve(3 * triangles.size());
  for (int32_t t : triangles)
    for (int k = 0; k < 3; ++k) {
      const int32_t v = mesh.F(t, k);
      Eigen::Vector3f p = mesh.V.row(v).transpose();
      if (delta) p += delta->row(v).transpose();
      corners.push_back(eye.axes * (p - eye.centre));
    }
  return FrontSurface(std::move(corners));
}

}  // namespace

EyeParts find_eye_parts(const Mesh& mesh, const Landmarks& landmarks) {
  EyeParts out;
  if (landmarks.points.size() != static_cast<size_t>(kNumLandmarks)) return out;
  int32_t num_parts = 0;
  const std::vector<int32_t> part = mapping::landmark_free_parts(mesh, landmarks, &num_parts);
  if (num_parts == 0) return out;
  // landmark_free_parts gives -1 both to the face and to stray points.
  std::vector<char> on_triangle(size_t(mesh.num_vertices()), 0);
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t)
    for (int k = 0; k < 3; ++k) on_triangle[size_t(mesh.F(t, k))] = 1;
  auto P = [&](int k) { return value_at(mesh.V, mesh.F, landmarks.points[size_t(k)]); };
  struct Which {
    const char* name;
    int first, outer, inner;  // the six landmarks from `first`; the corners
  };
  for (const Which& w : {Which{"right eye", 36, 36, 39}, Which{"left eye", 42, 45, 42}}) {
    EyeParts::Eye eye;
    eye.name = w.name;
    for (int k = 0; k < 6; ++k) eye.centre += P(w.first + k) / 6.0f;
    const Eigen::Vector3f span = P(w.inner) - P(w.outer);
    eye.width = span.norm();
    if (!(eye.width > 0)) continue;
    const Eigen::Vector3f across = span / eye.width;
    // Upper lid landmarks minus lower (36-41: 37, 38 over 41, 40; 42-47: 43, 44 over 47, 46).
    Eigen::Vector3f up = 0.5f * (P(w.first + 1) + P(w.first + 2)) - 0.5f * (P(w.first + 4) + P(w.first + 5));
    up -= up.dot(across) * across;
    if (!(up.norm() > 0)) continue;
    up.normalize();
    Eigen::Vector3f outward = across.cross(up);
    // Each part's centroid and extent in the eye's frame (out still unsigned).
    std::vector<Eigen::Vector3f> sum(size_t(num_parts), Eigen::Vector3f::Zero());
    std::vector<int64_t> count(size_t(num_parts), 0);
    std::vector<float> lo(size_t(num_parts), INFINITY), hi(size_t(num_parts), -INFINITY);
    for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) {
      const int32_t p = part[size_t(v)];
      if (p < 0) continue;
      const Eigen::Vector3f d = mesh.V.row(v).transpose() - eye.centre;
      sum[size_t(p)] += d;
      ++count[size_t(p)];
      lo[size_t(p)] = std::min(lo[size_t(p)], d.dot(across));
      hi[size_t(p)] = std::max(hi[size_t(p)], d.dot(across));
    }
    // Of the parts centred on the eye, the one with the most vertices: the eyeball. Not all of
    // them: a rig's other eye parts can be meant to lie under the lid. ICT FaceKit's lid passes
    // 0.08 eye widths behind its transparent cornea shell in its own blink; with the shell
    // counted, the way back of the Jeeliz boy's double transfer moved ICT's lids out in front of
    // it (12.80 -> 13.19 %; 12.93 % with the eyeball alone, 12.80 once the skin's cover counted:
    // visible_behind).
    int32_t chosen = -1;
    Eigen::Vector3f behind = Eigen::Vector3f::Zero();
    for (int32_t p = 0; p < num_parts; ++p) {
      if (count[size_t(p)] == 0) continue;
      const Eigen::Vector3f m = sum[size_t(p)] / float(count[size_t(p)]);
      if (std::abs(m.dot(across)) < 0.5f * eye.width && std::abs(m.dot(up)) < 0.3f * eye.width &&
          std::abs(m.dot(outward)) < 1.5f * eye.width && hi[size_t(p)] - lo[size_t(p)] < 4.0f * eye.width &&
          (chosen < 0 || count[size_t(p)] > count[size_t(chosen)])) {
        chosen = p;
        behind = m;
      }
    }
    if (chosen < 0) continue;
    if (behind.dot(outward) > 0) outward = -outward;  // the eyeball sits behind the lids
    eye.axes.row(0) = across.transpose();
    eye.axes.row(1) = up.transpose();
    eye.axes.row(2) = outward.transpose();
    for (Eigen::Index t = 0; t < mesh.F.rows(); ++t)
      if (part[size_t(mesh.F(t, 0))] == chosen) eye.triangles.push_back(int32_t(t));
    {
      std::set<int32_t> corners;
      for (int32_t t : eye.triangles)
        for (int k = 0; k < 3; ++k) corners.insert(mesh.F(t, k));
      eye.vertices.assign(corners.begin(), corners.end());
    }
    eye.neutral_front = std::make_shared<const FrontSurface>(front_surface(eye, eye.triangles, mesh, nullptr));
    const FrontSurface& front = *eye.neutral_front;
    const float W = eye.width;
    std::vector<char> in_box(size_t(mesh.num_vertices()), 0);  // the face's vertices around the eye
    for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) {
      if (part[size_t(v)] >= 0 || !on_triangle[size_t(v)]) continue;  // the face's vertices only
      const Eigen::Vector3f q = eye.axes * (mesh.V.row(v).transpose() - eye.centre);
      if (std::abs(q.x()) > W || q.y() < -W || q.y() > 2 * W || std::abs(q.z()) > W) continue;
      in_box[size_t(v)] = 1;
      float z = 0;
      if (front.at(q.x(), q.y(), &z) && q.z() >= z - 1e-3f * W) eye.lid.push_back(int32_t(v));
    }
    if (eye.lid.empty()) continue;
    for (Eigen::Index t = 0; t < mesh.F.rows(); ++t)
      for (int k = 0; k < 3; ++k)
        if (const int32_t v = mesh.F(t, k); in_box[size_t(v)]) {
          eye.skin_triangles.push_back(int32_t(t));
          break;
        }
    out.eyes.push_back(std::move(eye));
  }
  return out;
}

namespace {

// The lid vertices `delta` takes behind the eye's moved eyeball where nothing else of the face
// lies in front of it (those are what a render shows as the eyeball through the lid), each with
// how far behind it it is (mesh units, along the out axis); and the LidDepth of them.
LidDepth visible_behind(const EyeParts::Eye& eye, const Mesh& mesh, const MatrixX3f& delta,
                        std::vector<std::pair<int32_t, float>>* out) {
  LidDepth d;
  // Moves below a thousandth of the eye's width count as still: a rig's deltas carry rounding
  // everywhere (ICT FaceKit's jawOpen moves its eyeballs by 0.2 microns), and a lid vertex that
  // moves less over an eyeball that does cannot end a hundredth of a width behind it (the
  // count's threshold); the depth reported is then off by at most 0.002 widths.
  const float still2 = 1e-6f * eye.width * eye.width;
  auto moves = [&](int32_t v) { return delta.row(v).squaredNorm() > still2; };
  const bool parts_move = std::any_of(eye.vertices.begin(), eye.vertices.end(), moves);
  // A still eyeball (most shapes): only the lid vertices that move can end up behind it.
  std::vector<int32_t> lid;
  for (int32_t v : eye.lid)
    if (parts_move || moves(v)) lid.push_back(v);
  if (lid.empty()) return d;
  std::unique_ptr<FrontSurface> moved;
  if (parts_move || !eye.neutral_front) moved = std::make_unique<FrontSurface>(front_surface(eye, eye.triangles, mesh, &delta));
  const FrontSurface& front = moved ? *moved : *eye.neutral_front;
  struct Behind {
    int32_t v;
    Eigen::Vector3f q;
    float z;
  };
  std::vector<Behind> behind;
  for (int32_t v : lid) {
    const Eigen::Vector3f q = eye.axes * ((mesh.V.row(v) + delta.row(v)).transpose() - eye.centre);
    float z = 0;
    if (front.at(q.x(), q.y(), &z) && z - q.z() > 0.01f * eye.width) behind.push_back({v, q, z});
  }
  if (behind.empty()) return d;
  // The face's own front over the eye, moved: where a lid has thickness (ICT FaceKit's), its
  // lining dips behind the eyeball under the outer skin, which hides it (ICT's own shapes take
  // the lining up to 0.12 eye widths behind its eyeball).
  const FrontSurface skin = front_surface(eye, eye.skin_triangles, mesh, &delta);
  for (const Behind& b : behind) {
    float s = 0;
    if (skin.at(b.q.x(), b.q.y(), &s) && s > b.z + 0.01f * eye.width) continue;  // skin in front of the eyeball
    ++d.vertices;
    d.depth = std::max(d.depth, double(b.z - b.q.z()) / double(eye.width));
    if (out) out->push_back({b.v, b.z - b.q.z()});
  }
  return d;
}

}  // namespace

LidDepth lid_depth(const EyeParts::Eye& eye, const Mesh& mesh, const MatrixX3f& delta) {
  return visible_behind(eye, mesh, delta, nullptr);
}

void find_eye_parts_of_both(const Mesh& source, const Landmarks& source_landmarks, const Mesh& target,
                            const Landmarks& target_landmarks, EyeParts* source_eyes, EyeParts* target_eyes) {
  *target_eyes = find_eye_parts(target, target_landmarks);
  *source_eyes = target_eyes->empty() ? EyeParts{} : find_eye_parts(source, source_landmarks);
}

const EyeParts::Eye* find_eye(const EyeParts& eyes, const std::string& name) {
  for (const EyeParts::Eye& e : eyes.eyes)
    if (name == e.name) return &e;
  return nullptr;
}

int64_t keep_lids_in_front(const EyeParts& target_eyes, const Mesh& target, const EyeParts& source_eyes,
                           const Mesh& source, const MatrixX3f& source_delta, MatrixX3f& target_delta,
                           double clearance) {
  int64_t moved = 0;
  for (const EyeParts::Eye& eye : target_eyes.eyes) {
    const EyeParts::Eye* se = find_eye(source_eyes, eye.name);
    if (!se) continue;  // no eyeball in the source to say how deep its lid may go
    std::vector<std::pair<int32_t, float>> behind;
    const LidDepth t = visible_behind(eye, target, target_delta, &behind);
    if (t.vertices == 0 || !(t.depth > lid_depth(*se, source, source_delta).depth + kLidDepthMargin)) continue;
    const Eigen::Vector3f out = eye.axes.row(2).transpose();
    // The moves, and the skin around the eye near a moved vertex (as the shape leaves them) taking
    // its move too: the other lid where a closed lid covers it, the rest fading out.
    const float near = float(kLidMoveSpread) * eye.width, fade = 2 * near;
    std::vector<std::pair<int32_t, float>> moves;
    std::vector<char> is_behind(size_t(target.num_vertices()), 0);
    for (const auto& [v, depth] : behind) {
      is_behind[size_t(v)] = 1;
      moves.emplace_back(v, depth + float(clearance) * eye.width);
    }
    const size_t num_behind = moves.size();
    std::vector<int32_t> around;
    for (int32_t f : eye.skin_triangles)
      for (int k = 0; k < 3; ++k) around.push_back(target.F(f, k));
    std::sort(around.begin(), around.end());
    around.erase(std::unique(around.begin(), around.end()), around.end());
    for (int32_t u : around) {
      if (is_behind[size_t(u)]) continue;
      const Eigen::Vector3f pu = (target.V.row(u) + target_delta.row(u)).transpose();
      float take = 0;
      for (size_t k = 0; k < num_behind; ++k) {
        const int32_t v = moves[k].first;
        const float d = (pu - (target.V.row(v) + target_delta.row(v)).transpose()).norm();
        if (d >= fade) continue;
        take = std::max(take, (d <= near ? 1.0f : (fade - d) / (fade - near)) * moves[k].second);
      }
      if (take > 0) moves.emplace_back(u, take);
    }
    for (const auto& [v, move] : moves) {
      // The lid landmarks' corners move too, though the lid fit aimed them at the other lid;
      // left in place, they notched the closed lid where the cap showed through (cheekSquint_R,
      // eyeLookDown_R).
      target_delta.row(v) += (move * out).transpose();
      ++moved;
    }
  }
  return moved;
}

}  // namespace facexfer::transfer
