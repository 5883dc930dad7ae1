#include "host/transfer/quality.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "host/mapping/build_mapping.h"
#include "host/mesh/adjacency.h"
#include "host/transfer/eye_parts.h"
#include "host/transfer/lid_fit.h"
#include "host/transfer/rigid_parts.h"

namespace facexfer::transfer {

namespace {

// Whether one surface point's corners (a vertex point's vertex, a triangle point's three) are all
// corners of the other's: both on one triangle, or one on a corner of the other's triangle.
bool one_triangle(const MatrixX3i& F, const SurfacePoint& a, const SurfacePoint& b) {
  auto corners = [&](const SurfacePoint& p, int32_t out[3]) {
    if (p.vertex >= 0) {
      out[0] = out[1] = out[2] = p.vertex;
    } else {
      for (int k = 0; k < 3; ++k) out[k] = F(p.triangle, k);
    }
  };
  int32_t ca[3], cb[3];
  corners(a, ca);
  corners(b, cb);
  auto within = [](const int32_t* x, const int32_t* y) {
    for (int i = 0; i < 3; ++i)
      if (x[i] != y[0] && x[i] != y[1] && x[i] != y[2]) return false;
    return true;
  };
  return within(ca, cb) || within(cb, ca);
}

// Unit up axis of a face (see compute_quality), and the eye line's length.
struct FaceFrame {
  Eigen::Vector3f up;
  double eye_width;
};
FaceFrame face_frame(const Mesh& m, const Landmarks& l) {
  auto P = [&](int i) { return value_at(m.V, m.F, l.points[i]); };
  Eigen::Vector3f eyes = Eigen::Vector3f::Zero();
  for (int i = 36; i <= 47; ++i) eyes += P(i) / 12.0f;
  Eigen::Vector3f right = P(45) - P(36);
  const double width = right.norm();
  if (width > 0) right /= static_cast<float>(width);
  Eigen::Vector3f up = eyes - P(8);
  up -= up.dot(right) * right;
  const float n = up.norm();
  return {n > 0 ? Eigen::Vector3f(up / n) : Eigen::Vector3f::UnitY(), width};
}

// Triangles of V (F) whose normal turns past 90 degrees under D; `small` (when given) counts those
// of them whose neutral area is below small_area.
int64_t count_flips(const MatrixX3f& V, const MatrixX3f& D, const MatrixX3i& F, double small_area = 0,
                    int64_t* small = nullptr) {
  int64_t flips = 0;
  if (small) *small = 0;
  // A triangle none of whose corners moves keeps its normal exactly (a + 0 = a), so it is skipped
  // unread: most shapes leave half a face or more still, and this ran per shape on every triangle.
  std::vector<uint8_t> moves(static_cast<size_t>(D.rows()));
  for (Eigen::Index v = 0; v < D.rows(); ++v) moves[size_t(v)] = D(v, 0) != 0 || D(v, 1) != 0 || D(v, 2) != 0;
  for (Eigen::Index t = 0; t < F.rows(); ++t) {
    if (!moves[size_t(F(t, 0))] && !moves[size_t(F(t, 1))] && !moves[size_t(F(t, 2))]) continue;
    const Eigen::Vector3f a = V.row(F(t, 0)), b = V.row(F(t, 1)), c = V.row(F(t, 2));
    const Eigen::Vector3f n0 = (b - a).cross(c - a);
    if (n0.squaredNorm() == 0) continue;  // degenerate in the neutral: no orientation to keep
    const Eigen::Vector3f a1 = a + D.row(F(t, 0)).transpose(), b1 = b + D.row(F(t, 1)).transpose(),
                          c1 = c + D.row(F(t, 2)).transpose();
    if (n0.dot((b1 - a1).cross(c1 - a1)) < 0) {
      ++flips;
      if (small && 0.5 * double(n0.norm()) < small_area) ++*small;
    }
  }
  return flips;
}

// Flips beyond the source's that are worth a look: a mapping onto another topology moves a few
// triangles across a fold that the source already folds, so 10 % + 2 more are let pass.
int64_t flip_allowance(int64_t source_flips) { return source_flips + source_flips / 10 + 2; }

// value_at(V + D, F, p) without forming V + D (the same sums, so the same bits): the gaps below
// need a few points, and copying both meshes per shape cost as much as counting their flips.
Eigen::Vector3f moved_at(const MatrixX3f& V, const MatrixX3f& D, const MatrixX3i& F, const SurfacePoint& p) {
  if (p.triangle < 0) return (V.row(p.vertex) + D.row(p.vertex)).transpose();
  Eigen::Vector3f x = Eigen::Vector3f::Zero();
  for (int c = 0; c < 3; ++c) {
    const int32_t v = F(p.triangle, c);
    x += p.bary[c] * (V.row(v) + D.row(v)).transpose();
  }
  return x;
}

double max_norm(const MatrixX3f& D) { return D.rows() ? double(D.rowwise().norm().maxCoeff()) : 0.0; }

}  // namespace

double face_scale(const Mesh& source, const Landmarks& sl, const Mesh& target, const Landmarks& tl) {
  if (!sl.empty() && !tl.empty()) {
    const double s = (value_at(source.V, source.F, sl.points[45]) - value_at(source.V, source.F, sl.points[36])).norm();
    const double t = (value_at(target.V, target.F, tl.points[45]) - value_at(target.V, target.F, tl.points[36])).norm();
    if (s > 0 && t > 0) return t / s;
  }
  const Bounds bs = bounds(source.V), bt = bounds(target.V);
  const double s = (bs.max - bs.min).norm(), t = (bt.max - bt.min).norm();
  return s > 0 ? t / s : 1.0;
}

double displacement_scale(const Mapping& mapping) {
  std::vector<double> s;
  for (const Eigen::Matrix3f& A : mapping.region_maps) s.push_back(std::cbrt(std::abs(double(A.determinant()))));
  if (s.empty()) return 1.0;
  std::nth_element(s.begin(), s.begin() + s.size() / 2, s.end());
  return s[s.size() / 2];
}

ShapeQuality compute_quality(const QualityInputs& in, const std::string& name, const MatrixX3f& sd,
                             const MatrixX3f& td) {
  ShapeQuality q;
  q.name = name;
  const Mesh& S = *in.source;
  const Mesh& T = *in.target;
  q.flipped_triangles = count_flips(T.V, td, T.F, in.small_triangle_area, &q.flipped_small);
  q.source_flipped = count_flips(S.V, sd, S.F);
  Eigen::Index at = 0;
  q.max_displacement = td.rows() ? double(td.rowwise().norm().maxCoeff(&at)) : 0.0;
  q.source_max_displacement = max_norm(sd);
  q.source_reached_max_displacement = q.source_max_displacement;
  if (in.source_reached && in.source_reached->size() == size_t(sd.rows())) {
    double m = 0;
    for (Eigen::Index v = 0; v < sd.rows(); ++v)
      if ((*in.source_reached)[size_t(v)]) m = std::max(m, double(sd.row(v).norm()));
    q.source_reached_max_displacement = m;
  }
  // The lid fit's scale at the largest displacement's vertex, as this shape takes it: in
  // proportion to how far it closes the source's lid (the most it closes any pair).
  double factor = 1.0;
  if (in.lid_fit && in.source_landmarks) {
    const std::vector<int32_t>& fv = in.lid_fit->vertex;
    const auto it = std::lower_bound(fv.begin(), fv.end(), int32_t(at));
    if (it != fv.end() && *it == int32_t(at)) {
      const std::array<float, 4> c = lid_closure(*in.lid_fit, S, *in.source_landmarks, sd);
      factor = 1 + (double(in.lid_fit->factor[size_t(it - fv.begin())]) - 1) * double(*std::max_element(c.begin(), c.end()));
    }
  }
  q.displacement_ratio = q.source_reached_max_displacement > 0
                             ? q.max_displacement / (q.source_reached_max_displacement * in.scale * factor)
                             : 0;
  // Below 5 % of its largest displacement where the target maps, the shape moves parts the target
  // has none of; its carried motion is rounding or a triangle's edge at that part, and any ratio
  // of it is noise. (ICT FaceKit's PupilDilate_R reaches 1.0-1.1 % on the demo's face and on Lee
  // Perry-Smith, through a triangle at the iris's rim, and was flagged at "0.257 x the source's":
  // 12 microns; the next shape, eyeBlink, reaches half of its largest.)
  const bool unreached = q.source_max_displacement > 0 &&
                         q.source_reached_max_displacement < 0.05 * q.source_max_displacement;
  char buf[200];
  if (q.flipped_triangles - q.flipped_small > flip_allowance(q.source_flipped)) {
    std::snprintf(buf, sizeof buf, "%lld triangles flipped (source: %lld)", (long long)q.flipped_triangles,
                  (long long)q.source_flipped);
    q.warnings.push_back(buf);
  } else if (q.flipped_triangles > flip_allowance(q.source_flipped)) {
    std::snprintf(buf, sizeof buf,
                  "%lld triangles flipped (source: %lld), %lld of them under a tenth of the median triangle's area",
                  (long long)q.flipped_triangles, (long long)q.source_flipped, (long long)q.flipped_small);
    q.notes.push_back(buf);
  }
  if (unreached) {
    std::snprintf(buf, sizeof buf,
                  "moves only parts of the source that the target has no counterpart for (where the target maps, "
                  "%.2g of its largest displacement): nothing to carry",
                  q.source_reached_max_displacement / q.source_max_displacement);
    q.notes.push_back(buf);
  } else if (q.source_max_displacement > 0 && (q.displacement_ratio < 0.5 || q.displacement_ratio > 2.0)) {
    std::snprintf(buf, sizeof buf, "largest displacement %.3g x the source's (scaled)", q.displacement_ratio);
    q.warnings.push_back(buf);
  }
  if (in.target_eyes)
    for (const EyeParts::Eye& eye : in.target_eyes->eyes) {
      LidBehindEye b;
      b.eye = eye.name;
      const LidDepth t = lid_depth(eye, T, td);
      b.vertices = t.vertices;
      b.depth = t.depth;
      const EyeParts::Eye* se = in.source_eyes ? find_eye(*in.source_eyes, eye.name) : nullptr;
      if (se) b.source_depth = lid_depth(*se, S, sd).depth;
      if (se && b.vertices > 0 && b.depth > b.source_depth + kLidDepthMargin) {
        std::snprintf(buf, sizeof buf, "%s: the lid passes %.2g eye widths behind the eyeball at %lld vertices (source: %.2g)",
                      eye.name, b.depth, (long long)b.vertices, b.source_depth);
        q.warnings.push_back(buf);
      }
      q.lids_behind.push_back(b);
    }
  const bool have = in.source_landmarks && !in.source_landmarks->empty() && in.target_landmarks &&
                    !in.target_landmarks->empty();
  if (!have) return q;
  const Landmarks& SL = *in.source_landmarks;
  const Landmarks& TL = *in.target_landmarks;
  const FaceFrame sf = face_frame(S, SL), tf = face_frame(T, TL);
  for (const LandmarkPair& pair : kGapPairs) {
    GapQuality g;
    g.name = pair.name;
    g.upper = pair.upper;
    g.lower = pair.lower;
    const Eigen::Vector3f tu = moved_at(T.V, td, T.F, TL.points[pair.upper]),
                          tlo = moved_at(T.V, td, T.F, TL.points[pair.lower]);
    const Eigen::Vector3f su = moved_at(S.V, sd, S.F, SL.points[pair.upper]),
                          slo = moved_at(S.V, sd, S.F, SL.points[pair.lower]);
    const double source_neutral_gap =
        (value_at(S.V, S.F, SL.points[pair.upper]) - value_at(S.V, S.F, SL.points[pair.lower])).norm();
    g.gap = (tu - tlo).norm();
    g.neutral_gap = (value_at(T.V, T.F, TL.points[pair.upper]) - value_at(T.V, T.F, TL.points[pair.lower])).norm();
    g.source_gap = (su - slo).norm();
    g.source_neutral_gap = source_neutral_gap;
    g.expected_gap = g.source_gap * in.scale;
    // One lip before one triangle: it says what to mend (the landmarks).
    if (pair.upper >= 60 && in.lips_on_one_lip &&
        (*in.lips_on_one_lip)[static_cast<size_t>(&pair - kGapPairs) - 4]) {  // lips left, middle, right
      g.unmeasurable = kOnOneLip;
    } else if (one_triangle(T.F, TL.points[pair.upper], TL.points[pair.lower])) {
      g.unmeasurable = kOnOneTriangle;
    }
    g.signed_gap = (tu - tlo).dot(tf.up);
    g.source_signed_gap = (su - slo).dot(sf.up);
    g.crossed = g.signed_gap < -0.01 * tf.eye_width;
    g.crossed_in_source = g.source_signed_gap < -0.01 * sf.eye_width;
    if (!g.measurable()) {
      q.gaps.push_back(g);
      continue;
    }
    if (g.crossed && !g.crossed_in_source) {
      std::snprintf(buf, sizeof buf, "%s: upper landmark %d passes below %d by %.3g", pair.name, pair.upper, pair.lower,
                    -g.signed_gap);
      q.warnings.push_back(buf);
    }
    // Closed in the source's shape, and open in its neutral: the shape closes it. ICT FaceKit's
    // neutral lips touch, so without the second condition every shape "closed" them and a target
    // whose neutral lips part by 1.5 mm (person-40k-face) got the warning on brows and eyes.
    const double closed_below = 0.02 * sf.eye_width;
    const bool closes_in_source = g.source_gap < std::max(0.1 * source_neutral_gap, closed_below) &&
                                  source_neutral_gap >= closed_below;
    if (closes_in_source && g.gap > 0.25 * g.neutral_gap && g.gap > 0.02 * tf.eye_width) {
      std::snprintf(buf, sizeof buf, "%s: closes in the source but stays open (gap %.3g, neutral %.3g)", pair.name,
                    g.gap, g.neutral_gap);
      q.warnings.push_back(buf);
    }
    const double change = g.gap - g.neutral_gap;
    double expected_change = (g.source_gap - source_neutral_gap) * in.scale;
    const int pi = int(&pair - kGapPairs);
    if (in.lid_fit && pi < 4 && in.lid_fit->fitted_gap[size_t(pi)] >= 0 && g.source_gap < source_neutral_gap) {
      const double closed = in.lid_fit->source_closed[size_t(pi)];
      if (source_neutral_gap > closed) {
        const double closure = std::min(1.0, (source_neutral_gap - g.source_gap) / (source_neutral_gap - closed));
        expected_change = closure * (closed * in.scale - g.neutral_gap);
      }
    }
    if (std::abs(change - expected_change) > std::max(0.5 * std::abs(expected_change), 0.05 * tf.eye_width)) {
      std::snprintf(buf, sizeof buf, "%s: the gap changes by %.3g, the source's by %.3g (scaled)", pair.name, change,
                    expected_change);
      q.warnings.push_back(buf);
    }
    q.gaps.push_back(g);
  }
  return q;
}

double small_triangle_area(const Mesh& mesh) {
  std::vector<double> area;
  area.reserve(size_t(mesh.num_faces()));
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t) {
    const Eigen::Vector3f a = mesh.V.row(mesh.F(t, 0)), b = mesh.V.row(mesh.F(t, 1)), c = mesh.V.row(mesh.F(t, 2));
    if (const double x = 0.5 * double((b - a).cross(c - a).norm()); x > 0) area.push_back(x);
  }
  if (area.empty()) return 0;
  std::nth_element(area.begin(), area.begin() + area.size() / 2, area.end());
  return 0.1 * area[area.size() / 2];
}

std::array<bool, 3> lip_pairs_on_one_lip(const Mesh& mesh, const Landmarks& landmarks) {
  std::array<bool, 3> out{false, false, false};
  if (landmarks.points.size() != static_cast<size_t>(kNumLandmarks)) return out;
  const float width = (landmark_position(mesh, landmarks.points[60]) - landmark_position(mesh, landmarks.points[64])).norm();
  if (!(width > 0)) return out;
  const Csr nbr = vertex_neighbors(mesh.F, mesh.num_vertices());
  const mapping::LipSeeds seeds = mapping::lip_seeds(mesh, landmarks, nbr);
  if (!seeds.parted) return out;  // welded: the surface tells no sides
  const std::vector<float> du = edge_path_distances(nbr, mesh.V, seeds.upper, width);
  const std::vector<float> dl = edge_path_distances(nbr, mesh.V, seeds.lower, width);
  auto side = [&](int k) {  // 1 upper, -1 lower, 0 undecided
    const auto v = static_cast<size_t>(landmark_vertex(mesh, landmarks.points[size_t(k)]));
    return dl[v] > 2 * du[v] ? 1 : du[v] > 2 * dl[v] ? -1 : 0;
  };
  for (size_t i = 0; i < 3; ++i) {
    const int s = side(kGapPairs[4 + i].upper);
    out[i] = s != 0 && s == side(kGapPairs[4 + i].lower);
  }
  return out;
}

std::vector<uint8_t> reached_source_vertices(const Mapping& mapping, const Mesh& source, const RigidParts* rigid) {
  std::vector<char> carried(mapping.source_triangle.size(), 1);
  if (rigid)
    for (const RigidParts::Part& p : rigid->parts) {
      for (int32_t v : p.vertices) carried[size_t(v)] = 0;
      for (int32_t v : p.anchors) carried[size_t(v)] = 1;
    }
  std::vector<uint8_t> reached(size_t(source.num_vertices()), 0);
  for (size_t v = 0; v < mapping.source_triangle.size(); ++v)
    if (const int32_t t = mapping.source_triangle[v]; carried[v] && t >= 0 && t < source.num_faces())
      for (int k = 0; k < 3; ++k) reached[size_t(source.F(t, k))] = 1;
  return reached;
}

std::string quality_json(const std::vector<ShapeQuality>& report) {
  nlohmann::ordered_json shapes = nlohmann::ordered_json::array();
  for (const ShapeQuality& q : report) {
    nlohmann::ordered_json s;
    s["name"] = q.name;
    s["flipped_triangles"] = q.flipped_triangles;
    s["flipped_small_triangles"] = q.flipped_small;
    s["source_flipped_triangles"] = q.source_flipped;
    s["max_displacement"] = q.max_displacement;
    s["source_max_displacement"] = q.source_max_displacement;
    s["source_reached_max_displacement"] = q.source_reached_max_displacement;
    s["displacement_ratio"] = q.displacement_ratio;
    nlohmann::ordered_json gaps = nlohmann::ordered_json::array();
    for (const GapQuality& g : q.gaps)
      gaps.push_back({{"name", g.name},
                      {"upper", g.upper},
                      {"lower", g.lower},
                      {"measurable", g.measurable()},
                      {"unmeasurable", g.unmeasurable},
                      {"gap", g.gap},
                      {"neutral_gap", g.neutral_gap},
                      {"source_gap", g.source_gap},
                      {"source_neutral_gap", g.source_neutral_gap},
                      {"expected_gap", g.expected_gap},
                      {"signed_gap", g.signed_gap},
                      {"source_signed_gap", g.source_signed_gap},
                      {"crossed", g.crossed},
                      {"crossed_in_source", g.crossed_in_source}});
    s["gaps"] = gaps;
    nlohmann::ordered_json lids = nlohmann::ordered_json::array();
    for (const LidBehindEye& b : q.lids_behind)
      lids.push_back({{"eye", b.eye}, {"vertices", b.vertices}, {"depth", b.depth}, {"source_depth", b.source_depth}});
    s["lids_behind_eyes"] = lids;
    s["warnings"] = q.warnings;
    s["notes"] = q.notes;
    shapes.push_back(s);
  }
  nlohmann::ordered_json root;
  root["format"] = "facexfer-transfer-quality";
  root["units"] = "target mesh units (source_* fields: source units)";
  root["shapes"] = shapes;
  return root.dump(2) + "\n";
}

std::string quality_table(const std::vector<ShapeQuality>& report) {
  std::string out;
  char buf[400];
  std::snprintf(buf, sizeof buf, "%-22s %6s %9s %7s %9s %9s  %s\n", "shape", "flips", "max|d|", "ratio", "lid gap",
                "lip gap", "check");
  out += buf;
  for (const ShapeQuality& q : report) {
    double lid = 0, lip = 0;  // the smallest gap of each kind (the one that matters for closing)
    bool first_lid = true, first_lip = true;
    for (const GapQuality& g : q.gaps) {
      if (!g.measurable()) continue;
      const bool is_lip = g.upper >= 60;
      double& v = is_lip ? lip : lid;
      bool& first = is_lip ? first_lip : first_lid;
      v = first ? g.gap : std::min(v, g.gap);
      first = false;
    }
    // "-": no landmarks, or no measurable pair of that kind.
    std::string gaps_lid = first_lid ? "-" : (std::snprintf(buf, sizeof buf, "%.3g", lid), std::string(buf));
    std::string gaps_lip = first_lip ? "-" : (std::snprintf(buf, sizeof buf, "%.3g", lip), std::string(buf));
    std::string check = q.warnings.empty() ? (q.notes.empty() ? "ok" : "ok (note: " + q.notes.front() + ")")
                                           : "LOOK: " + q.warnings.front();
    if (q.warnings.size() > 1) check += " (+" + std::to_string(q.warnings.size() - 1) + " more)";
    std::snprintf(buf, sizeof buf, "%-22s %6lld %9.4g %7.3f %9s %9s  %s\n", q.name.c_str(),
                  (long long)q.flipped_triangles, q.max_displacement, q.displacement_ratio, gaps_lid.c_str(),
                  gaps_lip.c_str(), check.c_str());
    out += buf;
  }
  return out;
}

}  // namespace facexfer::transfer
