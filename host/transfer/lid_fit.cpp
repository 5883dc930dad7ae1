#include "host/transfer/lid_fit.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <map>
#include <set>

#include "host/transfer/quality.h"
#include "host/transfer/transfer_map.h"

namespace facexfer::transfer {

namespace {

// A vertex the surface point lies on (its component is the point's component).
int32_t vertex_of(const MatrixX3i& F, const SurfacePoint& p) { return p.vertex >= 0 ? p.vertex : F(p.triangle, 0); }

// Upper minus lower landmark of a pair in X (positions, or a displacement field: it is linear).
Eigen::Vector3f gap_vector(const MatrixX3f& X, const MatrixX3i& F, const Landmarks& l, const LandmarkPair& pair) {
  return value_at(X, F, l.points[size_t(pair.upper)]) - value_at(X, F, l.points[size_t(pair.lower)]);
}

// One eye: its two lid pairs (indices into kGapPairs) and its corners, outer first.
struct Eye {
  int outer_pair, inner_pair;
  int outer_corner, inner_corner;
  int first_landmark;  // 36 or 42: the eye's six landmarks
};
constexpr Eye kEyes[] = {{0, 1, 36, 39, 36}, {3, 2, 45, 42, 42}};

// Why these sizes, in units of the eye's corner-to-corner width W: the bump is flat (factor = the
// ratio) out to half its radii and falls to 1 smoothly at them. Across the eye it reaches 0.2 W
// past each corner (not the nose bridge); up, half a width (the lid crease, not the brow, which
// sits about 0.6 W above the eye's middle), or 1.2 x the eye's opening when that is more; in
// depth half a width either way.
constexpr double kRadiusAcross = 0.7, kRadiusUp = 0.5, kRadiusDepth = 0.5;

// The scale only shrinks the closing shape's carried motion (a narrower eye, whose lid the
// carried blink drives through the lower one); a wider eye closes by the move. Both reach a shape
// in proportion to how far it closes the source's lid. Scales up to 4 (3.5 on person-5k-face),
// when they still multiplied every eye shape's motion, took the ground truth's mean e_disp from
// 10.3 to 17.6 % there (`facexfer evaluate --protocol groundtruth --fit-lids`); with the move
// alone, 11.4 %, and the lids of every shared mesh still close. The shrinking scale, when it too
// reached every shape whole, gave the double transfer 5.77 / 11.19 / 15.75 % on Lee Perry-Smith /
// the Jeeliz boy / the fox, whose eyes are narrower (a smile's cheek under the eye, shrunk on
// the way there, is not scaled back on the way back, which moves); in proportion to closure,
// 5.29 / 10.72 / 14.70 % (without any fit 5.05 / 10.33 / 13.03 %, lids left open or crossed).
constexpr double kMinRatio = 0.1, kMaxRatio = 1.0;
// A move never exceeds twice the larger of the target's neutral gap and what is left to close
// after the scale. On a mesh too coarse to resolve a lid (at ~5k vertices a triangle can span the
// eye, corners on both lids) no move closes the gap, and the re-aim would grow the move to
// several gaps and throw the lid far past the lower one (21-30 mm off on person-5k-face).
constexpr double kMoveCap = 2.0;

// The corners that carry the lid landmarks of `pairs` (a landmark given as a vertex: that vertex;
// else its triangle's corners of non-zero weight), each with its lid: 1 upper, 0 lower. A corner
// of both an upper and a lower landmark is left out.
std::map<int32_t, double> landmark_corner_sides(const MatrixX3i& F, const Landmarks& l,
                                                std::initializer_list<const LandmarkPair*> pairs) {
  std::set<int32_t> upper, lower;
  auto corners = [&](int k, std::set<int32_t>& out) {
    const SurfacePoint& p = l.points[size_t(k)];
    if (p.vertex >= 0) {
      out.insert(p.vertex);
      return;
    }
    for (int c = 0; c < 3; ++c)
      if (p.bary(c) > 0) out.insert(F(p.triangle, c));
  };
  for (const LandmarkPair* pair : pairs) {
    corners(pair->upper, upper);
    corners(pair->lower, lower);
  }
  std::map<int32_t, double> side;
  for (int32_t v : upper)
    if (!lower.count(v)) side[v] = 1.0;
  for (int32_t v : lower)
    if (!upper.count(v)) side[v] = 0.0;
  return side;
}

// fit_lids with the landmarks' corners on their lids for the eyes of `corners_on_lids` (kEyes
// order); `capped` (per eye) is set where a pair's move ends at its cap after the re-aim.
Result<LidFit> fit_lids_with(const Mesh& source, const Landmarks& sl, const std::vector<MatrixX3f>& shapes,
                             const Mesh& target, const Landmarks& tl, const Mapping& mapping,
                             std::array<bool, 2> corners_on_lids, std::array<bool, 2>* capped) {
  *capped = {false, false};
  if (sl.empty() || tl.empty()) return error("lid fit: both faces need their 68 landmarks");
  for (size_t k = 0; k < shapes.size(); ++k)
    if (shapes[k].rows() != source.V.rows())
      return error("lid fit: shape " + std::to_string(k) + " has " + std::to_string(shapes[k].rows()) +
                   " rows, the source " + std::to_string(source.V.rows()) + " vertices");
  FX_RETURN_IF_ERROR(validate_mapping(mapping, source, target, "lid fit: the mapping"));
  const double scale = displacement_scale(mapping);
  LidFit fit;
  // The closing shape of each pair, and its closed gap on the source.
  std::array<int, 4> closing{-1, -1, -1, -1};
  LidGaps closed{-1, -1, -1, -1};
  std::array<Eigen::Vector3f, 4> closed_vector;  // upper - lower on the source's closing shape
  for (int i = 0; i < 4; ++i) {
    const LandmarkPair& pair = kGapPairs[i];
    const Eigen::Vector3f g0 = gap_vector(source.V, source.F, sl, pair);
    const double neutral = double(g0.norm());
    for (size_t k = 0; k < shapes.size(); ++k) {
      const Eigen::Vector3f gv = g0 + gap_vector(shapes[k], source.F, sl, pair);
      const double g = double(gv.norm());
      if (g < 0.25 * neutral && (closing[size_t(i)] < 0 || g < closed[size_t(i)])) {
        closing[size_t(i)] = static_cast<int>(k);
        closed[size_t(i)] = g;
        closed_vector[size_t(i)] = gv;
      }
    }
  }
  std::vector<int> distinct;
  for (int k : closing)
    if (k >= 0 && std::find(distinct.begin(), distinct.end(), k) == distinct.end()) distinct.push_back(k);
  if (distinct.empty()) return fit;
  // Where pair i's closing shape stands in `distinct` (and in `picked`, `carried` below).
  auto closing_at = [&](int i) {
    return size_t(std::find(distinct.begin(), distinct.end(), closing[size_t(i)]) - distinct.begin());
  };
  // The closing shapes as the transfer carries them.
  FX_ASSIGN_OR_RETURN(ref::TransferMap map, pack_transfer_map(mapping, source, sl));
  FX_RETURN_IF_ERROR(ref::validate_transfer_map(map, "lid fit"));
  std::vector<MatrixX3f> picked;
  for (int k : distinct) picked.push_back(shapes[size_t(k)]);
  const std::vector<MatrixX3f> carried = ref::transfer(map, picked);
  std::array<Eigen::Vector3f, 4> goals;
  // Per pair, the most a move may reach (kMoveCap).
  LidGaps move_cap{0, 0, 0, 0};
  auto cap = [](const Eigen::Vector3f& m, double limit) -> Eigen::Vector3f {
    const double n = double(m.norm());
    return n > limit && n > 0 ? Eigen::Vector3f(m * float(limit / n)) : m;
  };
  for (int i = 0; i < 4; ++i) {
    if (closing[size_t(i)] < 0) continue;
    const MatrixX3f& d = carried[closing_at(i)];
    const LandmarkPair& pair = kGapPairs[i];
    const SurfacePoint& u = tl.points[size_t(pair.upper)];
    const Eigen::Vector3d g0 = gap_vector(target.V, target.F, tl, pair).cast<double>();
    const Eigen::Vector3d dg = gap_vector(d, target.F, tl, pair).cast<double>();
    fit.carried_gap[size_t(i)] = (g0 + dg).norm();
    // |g0 + a dg| = want: the smallest positive root, else the nearest approach.
    const double want = scale * closed[size_t(i)];
    const double qa = dg.squaredNorm(), qb = 2 * g0.dot(dg), qc = g0.squaredNorm() - want * want;
    if (!(qa > 0)) continue;
    const double disc = qb * qb - 4 * qa * qc;
    double a = -qb / (2 * qa);
    if (disc >= 0) {
      const double r1 = (-qb - std::sqrt(disc)) / (2 * qa), r2 = (-qb + std::sqrt(disc)) / (2 * qa);
      a = r1 > 0 ? r1 : r2;
    }
    if (!(a > 0)) continue;
    fit.ratio[size_t(i)] = std::clamp(a, kMinRatio, kMaxRatio);
    const Eigen::Vector3d scaled = g0 + fit.ratio[size_t(i)] * dg;
    fit.fitted_gap[size_t(i)] = scaled.norm();
    // The closed gap as the source has it, in the target's frame (the displacement map there).
    const Eigen::Vector3d goal = (map.maps[size_t(map.region[size_t(vertex_of(target.F, u))])] * closed_vector[size_t(i)]).cast<double>();
    goals[size_t(i)] = goal.cast<float>();
    move_cap[size_t(i)] = kMoveCap * std::max(g0.norm(), (goal - scaled).norm());
    fit.move[size_t(i)] = cap((goal - scaled).cast<float>(), move_cap[size_t(i)]);
    fit.source_neutral[size_t(i)] = double(gap_vector(source.V, source.F, sl, pair).norm());
    fit.source_closed[size_t(i)] = closed[size_t(i)];
  }

  int32_t num_components = 0;
  const std::vector<int32_t> component = welded_components(target, 1e-6, &num_components);
  std::vector<float> factor(size_t(target.num_vertices()), 1.0f);
  for (const Eye& eye : kEyes) {
    const bool has_outer = fit.fitted_gap[size_t(eye.outer_pair)] >= 0, has_inner = fit.fitted_gap[size_t(eye.inner_pair)] >= 0;
    if (!has_outer && !has_inner) continue;
    const double r_outer = fit.ratio[size_t(has_outer ? eye.outer_pair : eye.inner_pair)];
    const double r_inner = fit.ratio[size_t(has_inner ? eye.inner_pair : eye.outer_pair)];
    auto P = [&](int k) { return value_at(target.V, target.F, tl.points[size_t(k)]).cast<double>().eval(); };
    const Eigen::Vector3d outer = P(eye.outer_corner), inner = P(eye.inner_corner);
    const double width = (inner - outer).norm();
    if (!(width > 0)) continue;
    const bool moves = std::max(fit.move[size_t(eye.outer_pair)].norm(), fit.move[size_t(eye.inner_pair)].norm()) >
                       0.01 * width;
    const bool scales = std::abs(r_outer - 1) >= 0.01 || std::abs(r_inner - 1) >= 0.01;
    if (!moves && !scales) continue;
    const Eigen::Vector3d across = (inner - outer) / width;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (int k = 0; k < 6; ++k) centre += P(eye.first_landmark + k) / 6.0;
    const LandmarkPair& po = kGapPairs[eye.outer_pair];
    const LandmarkPair& pi = kGapPairs[eye.inner_pair];
    Eigen::Vector3d up = 0.5 * (P(po.upper) + P(pi.upper)) - 0.5 * (P(po.lower) + P(pi.lower));
    up -= up.dot(across) * across;
    if (!(up.norm() > 0)) up = across.unitOrthogonal();
    up.normalize();
    const Eigen::Vector3d depth = across.cross(up);
    // A wide-open eye (a cartoon's) has its lids farther up and down than half a width: the bump
    // reaches past them, so that they are inside its flat part.
    const double opening = std::max((P(po.upper) - P(po.lower)).norm(), (P(pi.upper) - P(pi.lower)).norm()) / width;
    const double radius_up = std::max(kRadiusUp, 1.2 * opening);
    // The upper lid: above the eye's middle line, fading in over the middle half of the opening.
    const double half_band = 0.25 * 0.5 * ((P(po.upper) - P(po.lower)).norm() + (P(pi.upper) - P(pi.lower)).norm());
    // The landmarks take the move through their triangles' corners. On a mesh too coarse to
    // resolve a lid, an upper landmark's triangle can reach below the band (a corner at the eye's
    // corner, 2 mm under its middle line, on person-5k-face), and the lid then never reaches the
    // lower one however far the move is re-aimed. Those corners are on their landmark's lid:
    // 1 for an upper landmark's, 0 for a lower's (a corner of both keeps the band's value).
    const std::map<int32_t, double> lid_corner = corners_on_lids[size_t(&eye - kEyes)]
                                                     ? landmark_corner_sides(target.F, tl, {&po, &pi})
                                                     : std::map<int32_t, double>{};
    std::set<int32_t> parts;
    for (int k = 0; k < 6; ++k) parts.insert(component[size_t(vertex_of(target.F, tl.points[size_t(eye.first_landmark + k)]))]);
    for (Eigen::Index v = 0; v < target.V.rows(); ++v) {
      if (!parts.count(component[size_t(v)])) continue;
      const Eigen::Vector3d p = target.V.row(v).cast<double>().transpose() - centre;
      const double x = p.dot(across) / width, y = p.dot(up) / width, z = p.dot(depth) / width;
      const double rho = std::sqrt(x * x / (kRadiusAcross * kRadiusAcross) + y * y / (radius_up * radius_up) +
                                   z * z / (kRadiusDepth * kRadiusDepth));
      if (rho >= 1) continue;
      const double s = std::min(1.0, 2.0 * (1.0 - rho));  // 1 inside rho 0.5, 0 at rho 1
      const double w = s * s * (3 - 2 * s);
      // Along the eye: the outer pair's ratio over its outer third, the inner's over the inner.
      const double t = std::clamp(((inner - outer).dot(p + centre - outer) / (width * width) - 1.0 / 3.0) * 3.0, 0.0, 1.0);
      const double ratio = r_outer + t * (r_inner - r_outer);
      const float outer_share = static_cast<float>(has_inner ? (has_outer ? 1 - t : 0.0) : 1.0);
      if (scales && w * std::abs(ratio - 1) > 0) {
        const float change = static_cast<float>(w * (ratio - 1));
        factor[size_t(v)] *= 1 + change;
        const int po_fit = has_outer ? eye.outer_pair : eye.inner_pair, pi_fit = has_inner ? eye.inner_pair : eye.outer_pair;
        fit.shrink_vertex.push_back(static_cast<int32_t>(v));
        fit.shrink_eye.push_back(static_cast<int8_t>(&eye == &kEyes[0] ? 0 : 1));
        fit.shrink_outer.push_back(outer_share);
        fit.shrink_outer_change.push_back(change * carried[closing_at(po_fit)].row(v).transpose());
        fit.shrink_inner_change.push_back(change * carried[closing_at(pi_fit)].row(v).transpose());
      }
      const double yu = p.dot(up);
      double side = half_band > 0 ? std::clamp((yu + half_band) / (2 * half_band), 0.0, 1.0) : (yu > 0 ? 1.0 : 0.0);
      if (const auto it = lid_corner.find(static_cast<int32_t>(v)); it != lid_corner.end()) side = it->second;
      const double wu = w * side * side * (3 - 2 * side);
      if (moves && wu > 0) {
        fit.move_vertex.push_back(static_cast<int32_t>(v));
        fit.move_eye.push_back(static_cast<int8_t>(&eye == &kEyes[0] ? 0 : 1));
        fit.move_weight.push_back(static_cast<float>(wu));
        fit.move_outer.push_back(outer_share);
      }
    }
  }
  for (Eigen::Index v = 0; v < target.V.rows(); ++v)
    if (factor[size_t(v)] != 1.0f) {
      fit.vertex.push_back(static_cast<int32_t>(v));
      fit.factor.push_back(factor[size_t(v)]);
    }
  // The moves were aimed as if the landmarks took them whole; they take them through their
  // triangles' corners, some of which lie outside the upper lid's band. Re-aim on the closing
  // shapes as transferred with the fit, a few fixed-point steps (each takes the gap the rest of
  // the way it measures; the landmarks take between half and all of a move, so this converges).
  if (!fit.move_vertex.empty()) {
    for (int step = 0; step < 4; ++step) {
      std::vector<MatrixX3f> now = carried;
      add_lid_moves(fit, source, sl, picked, now);
      for (int i = 0; i < 4; ++i) {
        if (closing[size_t(i)] < 0 || fit.fitted_gap[size_t(i)] < 0) continue;
        const MatrixX3f& d = now[closing_at(i)];
        const LandmarkPair& pair = kGapPairs[i];
        const Eigen::Vector3f g =
            gap_vector(target.V, target.F, tl, pair) + gap_vector(d, target.F, tl, pair);
        fit.move[size_t(i)] = cap(fit.move[size_t(i)] + goals[size_t(i)] - g, move_cap[size_t(i)]);
      }
    }
    for (int i = 0; i < 4; ++i)
      if (fit.fitted_gap[size_t(i)] >= 0 && double(fit.move[size_t(i)].norm()) >= (1 - 1e-4) * move_cap[size_t(i)])
        (*capped)[i == 0 || i == 1 ? 0 : 1] = true;
  }
  return fit;
}

}  // namespace

Result<LidFit> fit_lids(const Mesh& source, const Landmarks& sl, const std::vector<MatrixX3f>& shapes,
                        const Mesh& target, const Landmarks& tl, const Mapping& mapping) {
  // With the landmarks' corners on their lids first. Where that still leaves a pair's move at
  // its cap, the landmark's triangle reaches too far for any move (person-5k-face's left inner
  // lid: corners 2 mm under the eye's middle and 10 mm above it), and moving those corners whole
  // throws them: 17 mm on a blink whose truth moves 7 mm at most. That eye keeps the band alone.
  std::array<bool, 2> capped{false, false};
  FX_ASSIGN_OR_RETURN(LidFit fit, fit_lids_with(source, sl, shapes, target, tl, mapping, {true, true}, &capped));
  if (!capped[0] && !capped[1]) return fit;
  std::array<bool, 2> again{false, false};
  return fit_lids_with(source, sl, shapes, target, tl, mapping, {!capped[0], !capped[1]}, &again);
}

std::array<float, 4> lid_closure(const LidFit& fit, const Mesh& source, const Landmarks& sl, const MatrixX3f& field) {
  std::array<float, 4> closure{0, 0, 0, 0};
  if (sl.empty()) return closure;
  for (int i = 0; i < 4; ++i) {
    const double g0 = fit.source_neutral[size_t(i)], gc = fit.source_closed[size_t(i)];
    if (gc < 0 || !(g0 - gc > 0)) continue;
    const LandmarkPair& pair = kGapPairs[i];
    const double g = double((gap_vector(source.V, source.F, sl, pair) + gap_vector(field, source.F, sl, pair)).norm());
    closure[size_t(i)] = static_cast<float>(std::clamp((g0 - g) / (g0 - gc), 0.0, 1.0));
  }
  return closure;
}

void add_lid_moves(const LidFit& fit, const Mesh& source, const Landmarks& sl,
                   const std::vector<MatrixX3f>& source_fields, std::vector<MatrixX3f>& target_fields) {
  if (fit.empty() || sl.empty()) return;
  for (size_t s = 0; s < source_fields.size() && s < target_fields.size(); ++s) {
    const std::array<float, 4> closure = lid_closure(fit, source, sl, source_fields[s]);
    const float c[2][2] = {{closure[0], closure[1]}, {closure[3], closure[2]}};  // [eye][outer, inner]
    MatrixX3f& d = target_fields[s];
    for (size_t k = 0; k < fit.shrink_vertex.size(); ++k) {
      const float* ce = c[fit.shrink_eye[k]];
      const float o = fit.shrink_outer[k];
      d.row(fit.shrink_vertex[k]) +=
          (o * ce[0] * fit.shrink_outer_change[k] + (1 - o) * ce[1] * fit.shrink_inner_change[k]).transpose();
    }
    const Eigen::Vector3f m[2][2] = {{c[0][0] * fit.move[0], c[0][1] * fit.move[1]},
                                     {c[1][0] * fit.move[3], c[1][1] * fit.move[2]}};
    for (size_t k = 0; k < fit.move_vertex.size(); ++k) {
      const auto& em = m[fit.move_eye[k]];
      const float o = fit.move_outer[k];
      d.row(fit.move_vertex[k]) += fit.move_weight[k] * (o * em[0] + (1 - o) * em[1]).transpose();
    }
  }
}

}  // namespace facexfer::transfer
