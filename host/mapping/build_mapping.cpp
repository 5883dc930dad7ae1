#include "host/mapping/build_mapping.h"

#include "host/mesh/weld.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <initializer_list>
#include <chrono>
#include <cmath>
#include <limits>
#include <cstdio>
#include <numeric>
#include <set>

#include "cpu_reference/classify.h"
#include "cpu_reference/knn_relabel.h"
#include "cpu_reference/parallel.h"
#include "cpu_reference/vertex_normals.h"
#include "host/mapping/canonical.h"
#include "host/mapping/face_template.h"
#include "host/mapping/landmark_warp.h"
#include "host/mapping/mapping_io.h"
#include "host/mesh/adjacency.h"
#include "kernels/classify.h"
#include "kernels/knn_relabel.h"
#include "kernels/project.h"

namespace facexfer::mapping {

namespace {

using Clock = std::chrono::steady_clock;

class Timer {
 public:
  explicit Timer(std::vector<StepTime>* steps) : steps_(steps) {}
  void lap(const std::string& name) {
    const auto now = Clock::now();
    steps_->push_back({name, std::chrono::duration<double, std::milli>(now - last_).count()});
    last_ = now;
  }

 private:
  std::vector<StepTime>* steps_;
  Clock::time_point last_ = Clock::now();
};

MatrixX2f xy(const MatrixX3f& p) { return p.leftCols<2>(); }

// Vertices this close (relative to the bounding box diagonal) are one when parts are counted: a
// head exported in pieces along its UV seams (the Jeeliz boy: 655 pieces, 16 once welded) is one
// part, not a face with hundreds of "inner parts".
constexpr double kWeldTolerance = 1e-6;

// 0 for vertices of a part that holds a landmark (or of no part: a stray point), 1 for the others
// (inner parts: separate eyeballs, teeth, tongue...).
std::vector<int32_t> vertex_classes(const Mesh& mesh, const Landmarks& landmarks) {
  std::vector<int32_t> cls = landmark_free_parts(mesh, landmarks, nullptr);
  for (int32_t& c : cls) c = c >= 0 ? 1 : 0;
  return cls;
}

// The frame of a super-triangle (a, b, c) for the affine map: columns b - a, c - a and the unit
// normal scaled by sqrt(area), so that the offset along the normal scales with the triangle's
// size (the deformation-transfer construction the paper uses).
Eigen::Matrix3d triangle_frame(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                               bool* ok) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a, n = e1.cross(e2);
  const double len = n.norm();
  Eigen::Matrix3d f;
  *ok = len > 1e-12 * std::max(e1.squaredNorm(), e2.squaredNorm()) && len > 0;
  if (!*ok) return Eigen::Matrix3d::Identity();
  f.col(0) = e1;
  f.col(1) = e2;
  f.col(2) = n / len * std::sqrt(0.5 * len);
  return f;
}

// Distance from p to the triangle (a, b, c) in the plane (0 inside).
double distance_to_triangle_2d(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                               const Eigen::Vector2d& c) {
  auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) { return u.x() * v.y() - u.y() * v.x(); };
  const double s0 = cross(b - a, p - a), s1 = cross(c - b, p - b), s2 = cross(a - c, p - c);
  if ((s0 >= 0 && s1 >= 0 && s2 >= 0) || (s0 <= 0 && s1 <= 0 && s2 <= 0)) return 0;
  auto seg = [&](const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
    const Eigen::Vector2d e = v - u;
    const double len2 = e.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - u).dot(e) / len2, 0.0, 1.0) : 0.0;
    return (u + t * e - p).norm();
  };
  return std::min({seg(a, b), seg(b, c), seg(c, a)});
}

// MappingOptions::lip_sides_by_surface on one mesh: relabels the lip-region vertices whose side
// the surface contradicts. Returns how many it moved to the other lip; `parted` (#V, when given)
// marks the lip vertices whose side the surface decides (one lip's inner landmarks more than
// `ratio` times nearer along the edges than the other's: the mesh parts the lips there).
int64_t lip_sides_by_surface(const Mesh& mesh, const Csr& neighbors, const Landmarks& landmarks,
                             const MatrixX3f& landmark_xyz, const MatrixX3f& canon, const MatrixX3f& landmark_canon,
                             double ratio, std::vector<int32_t>& label, std::vector<char>* parted) {
  if (parted) parted->assign(static_cast<size_t>(mesh.num_vertices()), 0);
  auto vertex_of = [&](int i) { return landmark_vertex(mesh, landmarks.points[size_t(i)]); };
  // The inner lips meet at the slit: their landmarks are the two sides' seeds...
  std::vector<int32_t> upper, lower;
  for (int i : {61, 62, 63}) upper.push_back(vertex_of(i));
  for (int i : {65, 66, 67}) lower.push_back(vertex_of(i));
  const float radius = (landmark_xyz.row(60) - landmark_xyz.row(64)).norm();  // the mouth's width
  if (!(radius > 0)) return 0;
  std::vector<float> du = edge_path_distances(neighbors, mesh.V, upper, radius);
  // ... unless they do not show the mesh parting the lips (66 within half a mouth width of the
  // upper ones along the edges) while the quarter-way seeds of lip_seeds do: 62 and 66 then sit
  // on one lip (the Jeeliz boy; Lee Perry-Smith with the landmarks `facexfer landmarks` finds,
  // whose 66 lies on the upper lip's fold). Everywhere else the inner landmarks stay the seeds:
  // the quarter-way ones everywhere moved the double transfer by -0.6 (the boy) to +1.7 points
  // (MediaPipe, 34.2 -> 35.9 %; person-40k-face 9.7 -> 10.2 %).
  if (!(du[size_t(vertex_of(66))] > 0.5f * radius)) {
    const LipSeeds quarter = lip_seeds(mesh, landmarks, neighbors);
    if (quarter.parted) {
      upper = quarter.upper;
      lower = quarter.lower;
      du = edge_path_distances(neighbors, mesh.V, upper, radius);
    }
  }
  const std::vector<float> dl = edge_path_distances(neighbors, mesh.V, lower, radius);
  const MatrixX3i& st = super_triangles();
  int64_t moved = 0;
  for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v) {
    const int side = label[size_t(v)] >= 0 ? lip_side(label[size_t(v)]) : 0;
    if (side == 0) continue;
    const float own = side > 0 ? du[size_t(v)] : dl[size_t(v)], other = side > 0 ? dl[size_t(v)] : du[size_t(v)];
    const float near = std::min(own, other), far = std::max(own, other);
    if (parted && near < std::numeric_limits<float>::infinity() && far > ratio * near) (*parted)[size_t(v)] = 1;
    if (!(other < std::numeric_limits<float>::infinity()) || !(own > ratio * other)) continue;
    // The other lip's super-triangle nearest in the canonical plane.
    const Eigen::Vector2d p = canon.row(v).head<2>().cast<double>().transpose();
    double best = std::numeric_limits<double>::infinity();
    int32_t region = -1;
    for (int r = 0; r < kNumSuperTriangles; ++r) {
      if (lip_side(r) != -side) continue;
      const double d = distance_to_triangle_2d(p, landmark_canon.row(st(r, 0)).head<2>().cast<double>().transpose(),
                                               landmark_canon.row(st(r, 1)).head<2>().cast<double>().transpose(),
                                               landmark_canon.row(st(r, 2)).head<2>().cast<double>().transpose());
      if (d < best) {
        best = d;
        region = r;
      }
    }
    if (region < 0) continue;
    label[size_t(v)] = region;
    ++moved;
  }
  return moved;
}

// 3D Morton code of each triangle's centroid (10 bits an axis over the mesh's bounding box).
std::vector<uint32_t> centroid_morton(const Mesh& mesh) {
  const Bounds b = bounds(mesh.V);
  const Eigen::Vector3f extent = (b.max - b.min).cwiseMax(1e-30f);
  auto spread = [](uint32_t x) {  // bits 0..9 to every third bit
    x &= 0x3ffu;
    x = (x | (x << 16)) & 0x030000ffu;
    x = (x | (x << 8)) & 0x0300f00fu;
    x = (x | (x << 4)) & 0x030c30c3u;
    x = (x | (x << 2)) & 0x09249249u;
    return x;
  };
  std::vector<uint32_t> code(static_cast<size_t>(mesh.num_faces()));
  for (int32_t t = 0; t < mesh.num_faces(); ++t) {
    const Eigen::Vector3f c =
        (mesh.V.row(mesh.F(t, 0)) + mesh.V.row(mesh.F(t, 1)) + mesh.V.row(mesh.F(t, 2))).transpose() / 3.0f;
    uint32_t q[3];
    for (int a = 0; a < 3; ++a)
      q[a] = static_cast<uint32_t>(std::clamp((c(a) - b.min(a)) / extent(a) * 1023.0f, 0.0f, 1023.0f));
    code[t] = spread(q[0]) | (spread(q[1]) << 1) | (spread(q[2]) << 2);
  }
  return code;
}

// A candidate list in Morton order (ids breaking ties): consecutive entries, and so project's
// chunks, are compact patches whose boxes rule them out for far points. Only the work depends
// on the order (ref::ProjectProblem::candidates).
void spatial_order(std::vector<int32_t>& list, const std::vector<uint32_t>& code) {
  std::sort(list.begin(), list.end(), [&](int32_t a, int32_t b) {
    return code[a] != code[b] ? code[a] < code[b] : a < b;
  });
}

int64_t count_labelled(const std::vector<int32_t>& l) {
  return std::count_if(l.begin(), l.end(), [](int32_t x) { return x >= 0; });
}

}  // namespace

std::vector<int32_t> landmark_free_parts(const Mesh& mesh, const Landmarks& landmarks, int32_t* count) {
  int32_t parts = 0;
  const std::vector<int32_t> comp = welded_components(mesh, kWeldTolerance, &parts);
  std::vector<char> has_landmark(static_cast<size_t>(parts), 0);
  for (const SurfacePoint& p : landmarks.points) {
    if (p.vertex >= 0) {
      has_landmark[comp[p.vertex]] = 1;
    } else {
      for (int k = 0; k < 3; ++k) has_landmark[comp[mesh.F(p.triangle, k)]] = 1;
    }
  }
  std::vector<char> on_triangle(comp.size(), 0);
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t)
    for (int k = 0; k < 3; ++k) on_triangle[mesh.F(t, k)] = 1;
  // Renumbered densely, in the order of the parts' lowest vertices.
  std::vector<int32_t> id(static_cast<size_t>(parts), -1), out(comp.size(), -1);
  int32_t next = 0;
  for (size_t v = 0; v < comp.size(); ++v) {
    if (has_landmark[comp[v]] || !on_triangle[v]) continue;
    if (id[comp[v]] < 0) id[comp[v]] = next++;
    out[v] = id[comp[v]];
  }
  if (count) *count = next;
  return out;
}

LipSeeds lip_seeds(const Mesh& mesh, const Landmarks& landmarks, const Csr& neighbors) {
  LipSeeds out;
  if (landmarks.points.size() != static_cast<size_t>(kNumLandmarks)) return out;
  auto pos = [&](int i) { return landmark_position(mesh, landmarks.points[size_t(i)]); };
  const float width = (pos(60) - pos(64)).norm();
  if (!(width > 0)) return out;
  std::vector<int32_t> inner;
  for (int i = 60; i <= 67; ++i) inner.push_back(landmark_vertex(mesh, landmarks.points[size_t(i)]));
  const std::vector<float> reach = edge_path_distances(neighbors, mesh.V, inner, 2 * width);
  auto nearest_reached = [&](const Eigen::Vector3f& q) {
    int32_t best = -1;
    float best_d = std::numeric_limits<float>::infinity();
    for (Eigen::Index v = 0; v < mesh.V.rows(); ++v)
      if (reach[size_t(v)] < std::numeric_limits<float>::infinity())
        if (const float d = (mesh.V.row(v) - q.transpose()).squaredNorm(); d < best_d) {
          best_d = d;
          best = static_cast<int32_t>(v);
        }
    return best;
  };
  for (const auto& [in, outer] : {std::pair{61, 50}, std::pair{62, 51}, std::pair{63, 52}})
    out.upper.push_back(nearest_reached(pos(in) + 0.25f * (pos(outer) - pos(in))));
  for (const auto& [in, outer] : {std::pair{67, 58}, std::pair{66, 57}, std::pair{65, 56}})
    out.lower.push_back(nearest_reached(pos(in) + 0.25f * (pos(outer) - pos(in))));
  out.parted = edge_path_distances(neighbors, mesh.V, out.upper, 0.5f * width)[size_t(out.lower[1])] ==
               std::numeric_limits<float>::infinity();
  return out;
}

Result<DisplacementFrame> displacement_frame(const MatrixX3f& source_landmarks, const MatrixX3f& target_landmarks,
                                             double scale_option) {
  if (source_landmarks.rows() != kNumLandmarks || target_landmarks.rows() != kNumLandmarks)
    return error("displacement frame: expected 68 landmarks on both faces");
  auto columns = [](const MatrixX3f& l, auto&& rows) {
    Eigen::Matrix3Xd out(3, Eigen::Index(rows.size()));
    Eigen::Index i = 0;
    for (int k : rows) out.col(i++) = l.row(k).transpose().cast<double>();
    return out;
  };
  std::vector<int> size_rows;
  for (int k = kSizeLandmarkFirst; k <= kSizeLandmarkLast; ++k) size_rows.push_back(k);
  const Eigen::Matrix3Xd a = columns(source_landmarks, size_rows), b = columns(target_landmarks, size_rows);
  const Eigen::Matrix3Xd ta = columns(source_landmarks, kTurnLandmarks), tb = columns(target_landmarks, kTurnLandmarks);
  if (!a.allFinite() || !b.allFinite() || !ta.allFinite() || !tb.allFinite())
    return error("displacement frame: landmarks are not finite");
  const double spread_a = (a.colwise() - a.rowwise().mean()).norm(), spread_b = (b.colwise() - b.rowwise().mean()).norm();
  const double ratio = spread_b / spread_a;
  // The turn: Kabsch on the turn landmarks about their centroids (no reflection).
  const Eigen::Matrix3d cov = (tb.colwise() - tb.rowwise().mean()) * (ta.colwise() - ta.rowwise().mean()).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d fix = Eigen::Matrix3d::Identity();
  fix(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  const bool spans = svd.singularValues()(1) > 1e-12 * std::max(1.0, svd.singularValues()(0));
  if (!(ratio > 0) || !std::isfinite(ratio))
    return error("displacement frame: the landmarks of the upper face (17-47) span no volume on one of the faces");
  if (!spans) return error("displacement frame: the eye corners and the nose bridge (27-30) lie on one line on one of the faces");
  DisplacementFrame f;
  f.rotation = svd.matrixU() * fix * svd.matrixV().transpose();
  f.size_ratio = ratio;
  if (scale_option > 0) {
    f.scale = scale_option;
  } else if (scale_option == kScaleBySize) {
    f.scale = ratio;
  } else {
    f.scale = ratio >= kSameUnitsMin && ratio <= kSameUnitsMax ? 1.0 : ratio;
  }
  return f;
}

MatrixX3f mapped_positions(const Mapping& m, const Mesh& source) {
  MatrixX3f out(static_cast<Eigen::Index>(m.source_triangle.size()), 3);
  for (Eigen::Index i = 0; i < out.rows(); ++i) {
    const int32_t t = m.source_triangle[i];
    if (t < 0) {
      out.row(i).setConstant(std::numeric_limits<float>::quiet_NaN());
      continue;
    }
    out.row(i) = m.bary(i, 0) * source.V.row(source.F(t, 0)) + m.bary(i, 1) * source.V.row(source.F(t, 1)) +
                 m.bary(i, 2) * source.V.row(source.F(t, 2));
  }
  return out;
}

Result<Mapping> build_mapping(const Rig& source, const Mesh& target, const Landmarks& target_landmarks,
                              const MappingOptions& options, const vk::Device* device, MappingReport* report) {
  return build_mapping(source.neutral, source.landmarks, target, target_landmarks, options, device, report);
}

std::vector<int8_t> opening_sides(const Mesh& mesh, const Landmarks& landmarks) {
  std::vector<int8_t> out(static_cast<size_t>(mesh.num_vertices()), 0);
  if (landmarks.points.size() != static_cast<size_t>(kNumLandmarks)) return out;
  const MatrixX3f lm = landmark_positions(mesh, landmarks);
  auto mean = [&](std::initializer_list<int> ids) {
    Eigen::Vector3f m = Eigen::Vector3f::Zero();
    for (int i : ids) m += lm.row(i).transpose();
    return Eigen::Vector3f(m / float(ids.size()));
  };
  struct Loop {
    std::vector<int> points;
    float reach;         // a tenth of the opening's width
    Eigen::Vector3f up;  // towards the upper lip or lid: nose over chin, brow over eye (closed or not)
  };
  auto unit = [](Eigen::Vector3f v) { return Eigen::Vector3f(v.norm() > 0 ? v.normalized() : v); };
  const std::array<Loop, 3> loops{
      Loop{{60, 61, 62, 63, 64, 65, 66, 67}, 0.1f * (lm.row(60) - lm.row(64)).norm(),
           unit(mean({31, 32, 33, 34, 35}) - mean({7, 8, 9}))},
      Loop{{36, 37, 38, 39, 40, 41}, 0.1f * (lm.row(36) - lm.row(39)).norm(),
           unit(mean({17, 18, 19, 20, 21}) - mean({36, 37, 38, 39, 40, 41}))},
      Loop{{42, 43, 44, 45, 46, 47}, 0.1f * (lm.row(42) - lm.row(45)).norm(),
           unit(mean({22, 23, 24, 25, 26}) - mean({42, 43, 44, 45, 46, 47}))}};
  // The point of a loop nearest p, and its distance.
  auto nearest = [&](const Loop& loop, const Eigen::Vector3f& p, Eigen::Vector3f* q) {
    float best = std::numeric_limits<float>::infinity();
    for (size_t i = 0; i < loop.points.size(); ++i) {
      const Eigen::Vector3f a = lm.row(loop.points[i]).transpose();
      const Eigen::Vector3f b = lm.row(loop.points[(i + 1) % loop.points.size()]).transpose();
      const Eigen::Vector3f ab = b - a;
      const float len2 = ab.squaredNorm();
      const float t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0f, 1.0f) : 0.0f;
      const Eigen::Vector3f x = a + t * ab;
      if (const float d = (p - x).norm(); d < best) {
        best = d;
        *q = x;
      }
    }
    return best;
  };
  std::vector<float> longest(out.size(), 0.0f);
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int32_t a = mesh.F(t, k), b = mesh.F(t, (k + 1) % 3);
      const float l = (mesh.V.row(a) - mesh.V.row(b)).norm();
      longest[size_t(a)] = std::max(longest[size_t(a)], l);
      longest[size_t(b)] = std::max(longest[size_t(b)], l);
    }
  // Which loop each vertex is near (-1: none).
  std::vector<int8_t> loop_of(out.size(), -1);
  for (int32_t v = 0; v < mesh.num_vertices(); ++v) {
    Eigen::Vector3f q;
    for (size_t l = 0; l < loops.size() && loop_of[size_t(v)] < 0; ++l)
      if (nearest(loops[l], mesh.V.row(v).transpose(), &q) <= loops[l].reach + longest[size_t(v)])
        loop_of[size_t(v)] = static_cast<int8_t>(l);
  }
  // The side of a vertex near a loop: where its triangles lie, summed (above or below the loop).
  std::vector<float> side(out.size(), 0.0f);
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t) {
    const Eigen::Vector3f c = (mesh.V.row(mesh.F(t, 0)) + mesh.V.row(mesh.F(t, 1)) + mesh.V.row(mesh.F(t, 2))).transpose() / 3.0f;
    for (int k = 0; k < 3; ++k) {
      const int32_t v = mesh.F(t, k);
      if (loop_of[size_t(v)] < 0) continue;
      const Loop& loop = loops[size_t(loop_of[size_t(v)])];
      Eigen::Vector3f q;
      nearest(loop, c, &q);
      side[size_t(v)] += (c - q).dot(loop.up);
    }
  }
  for (size_t v = 0; v < out.size(); ++v)
    if (loop_of[v] >= 0) out[v] = static_cast<int8_t>(2 * loop_of[v] + (side[v] > 0 ? 1 : 2));
  return out;
}

Mapping with_target_vertices(const Mapping& mapping, const std::vector<int32_t>& from) {
  Mapping m = mapping;
  const auto n = static_cast<Eigen::Index>(from.size());
  m.num_target_vertices = n;
  m.region.resize(size_t(n));
  m.source_triangle.resize(size_t(n));
  m.offset.resize(size_t(n));
  m.bary.resize(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto v = static_cast<size_t>(from[size_t(i)]);
    m.region[size_t(i)] = mapping.region[v];
    m.source_triangle[size_t(i)] = mapping.source_triangle[v];
    m.offset[size_t(i)] = mapping.offset[v];
    m.bary.row(i) = mapping.bary.row(Eigen::Index(v));
  }
  return m;
}

namespace {
// MappingOptions::weld_seams: the mapping of the welded target, given to every copy.
Mapping expand_mapping(const Mapping& welded, const Weld& weld, const Mesh& target, const Landmarks& landmarks) {
  Mapping m = with_target_vertices(welded, weld.to_welded);
  m.target_topology_hash = topology_hash(target);
  // A pinned landmark names the vertex its landmark names, else its welded vertex's first copy.
  for (size_t k = 0; k < m.landmark_target_vertex.size(); ++k) {
    const int32_t w = welded.landmark_target_vertex[k];
    const int32_t own = landmarks.points[size_t(welded.landmark_index[k])].vertex;
    m.landmark_target_vertex[k] = own >= 0 && weld.to_welded[size_t(own)] == w ? own : weld.first[size_t(w)];
  }
  return m;
}
}  // namespace

Result<Mapping> build_mapping(const Mesh& source, const Landmarks& source_landmarks, const Mesh& target,
                              const Landmarks& target_landmarks, const MappingOptions& options,
                              const vk::Device* device, MappingReport* report_out) {
  MappingReport local_report;
  MappingReport& report = report_out ? *report_out : local_report;
  report = MappingReport{};
  const auto start = Clock::now();
  Timer timer(&report.steps);
  FX_RETURN_IF_ERROR(validate_mesh(source, "source"));
  FX_RETURN_IF_ERROR(validate_mesh(target, "target"));
  if (!options.source_weld.to_welded.empty()) {
    const Weld& sw = options.source_weld;
    if (sw.to_welded.size() != static_cast<size_t>(source.num_vertices()))
      return error("source: the seam weld is of " + std::to_string(sw.to_welded.size()) + " vertices, the source has " +
                   std::to_string(source.num_vertices()));
    if (sw.copies() > 0) {
      MappingOptions so = options;
      so.source_weld = Weld{};
      const Mesh welded = sw.welded(source);
      Landmarks wl = source_landmarks;
      for (SurfacePoint& p : wl.points)
        if (p.vertex >= 0 && p.vertex < source.num_vertices()) p.vertex = sw.to_welded[size_t(p.vertex)];
      FX_ASSIGN_OR_RETURN(Mapping m, build_mapping(welded, wl, target, target_landmarks, so, device, &report));
      // The source as given: its counts, triangle list and landmarks (the triangles are the same rows).
      m.num_source_vertices = source.num_vertices();
      m.source_topology_hash = topology_hash(source);
      m.source_landmarks = source_landmarks;
      report.source_seam_copies = sw.copies();
      report.total_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
      return m;
    }
  }
  if (options.weld_seams && target_landmarks.points.size() == static_cast<size_t>(kNumLandmarks)) {
    FX_RETURN_IF_ERROR(validate_landmarks(target, target_landmarks, "target"));
    std::vector<char> apart(static_cast<size_t>(target.num_vertices()), 0);
    for (int32_t v : options.weld_apart)
      if (v >= 0 && v < target.num_vertices()) apart[size_t(v)] = 1;
    // Copies on two sides of an opening stay apart only where one piece of the mesh holds both,
    // as a cut's do: a mesh written piece by piece (one per face, as Blender writes a flat-shaded
    // import) had its lips joined before it was split, and is welded as it was. The sides and
    // pieces are worked out at the first pair of copies (most meshes have none).
    std::vector<int8_t> side;
    std::vector<int32_t> piece;
    const Weld weld = weld_coincident(target, [&](int32_t a, int32_t b) {
      if (apart[size_t(a)] != apart[size_t(b)]) return false;
      if (side.empty()) {
        side = opening_sides(target, target_landmarks);
        piece = connected_components(target, nullptr);
      }
      return side[size_t(a)] == side[size_t(b)] || piece[size_t(a)] != piece[size_t(b)];
    });
    if (weld.copies() > 0) {
      const Mesh welded = weld.welded(target);
      Landmarks wl = target_landmarks;
      for (SurfacePoint& p : wl.points)
        if (p.vertex >= 0) p.vertex = weld.to_welded[size_t(p.vertex)];
      MappingOptions wo = options;
      wo.weld_seams = false;
      FX_ASSIGN_OR_RETURN(const Mapping m,
                          build_mapping(source, source_landmarks, welded, wl, wo, device, &report));
      const auto t0 = Clock::now();
      Mapping out = expand_mapping(m, weld, target, target_landmarks);
      if (options.keep_detail) {
        // The target's intermediate results on every vertex too, each copy its welded vertex's.
        MappingDetail& d = report.detail;
        auto ints = [&](std::vector<int32_t>& x) {
          std::vector<int32_t> y(weld.to_welded.size());
          for (size_t v = 0; v < y.size(); ++v) y[v] = x[size_t(weld.to_welded[v])];
          x = std::move(y);
        };
        auto floats = [&](std::vector<float>& x) {
          std::vector<float> y(weld.to_welded.size());
          for (size_t v = 0; v < y.size(); ++v) y[v] = x[size_t(weld.to_welded[v])];
          x = std::move(y);
        };
        for (auto* x : {&d.target_classified, &d.target_labels, &d.target_class, &d.problem.list, &d.problem.near_map,
                        &d.problem.far_map, &d.projection.triangle})
          ints(*x);
        for (auto* x : {&d.problem.blend, &d.projection.offset, &d.projection.distance}) floats(*x);
        for (auto* x : {&d.target_classify_bary, &d.target_canonical, &d.problem.points, &d.problem.normals,
                        &d.projection.bary})
          *x = weld.expand(*x);
      }
      report.target_seam_copies = weld.copies();  // the counts above are of the welded vertices
      report.steps.push_back({"seam copies", std::chrono::duration<double, std::milli>(Clock::now() - t0).count()});
      report.total_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
      return out;
    }
  }
  if (source_landmarks.points.size() != static_cast<size_t>(kNumLandmarks))
    return error("source: the mapping needs the 68 landmarks of the source (none given)");
  if (target_landmarks.points.size() != static_cast<size_t>(kNumLandmarks))
    return error("target: the mapping needs the 68 landmarks of the target (give --target-landmarks, or find them "
                 "with `facexfer landmarks`)");
  FX_RETURN_IF_ERROR(validate_landmarks(source, source_landmarks, "source"));
  FX_RETURN_IF_ERROR(validate_landmarks(target, target_landmarks, "target"));
  if (source.num_faces() == 0) return error("source: no triangles to map onto");
  if (options.knn_k < 1) return error("knn k must be at least 1");
  report.device = device ? device->info().name : "CPU reference";
  report.source_vertices = source.num_vertices();
  report.source_triangles = source.num_faces();
  report.target_vertices = target.num_vertices();

  // 1. Canonical frames.
  const MatrixX3f src_lm = landmark_positions(source, source_landmarks);
  const MatrixX3f tgt_lm = landmark_positions(target, target_landmarks);
  auto src_frame_or = canonical_frame(src_lm);
  if (!src_frame_or.ok()) return src_frame_or.status().with_context("source");
  auto tgt_frame_or = canonical_frame(tgt_lm);
  if (!tgt_frame_or.ok()) return tgt_frame_or.status().with_context("target");
  const Similarity src_frame = *src_frame_or, tgt_frame = *tgt_frame_or;
  const MatrixX3f src_c = src_frame.apply(source.V), tgt_c = tgt_frame.apply(target.V);
  const MatrixX3f src_lm_c = src_frame.apply(src_lm), tgt_lm_c = tgt_frame.apply(tgt_lm);
  timer.lap("canonical frames");

  // 2. Classification of target and source vertices.
  const MatrixX3i& st = super_triangles();
  std::vector<int32_t> tgt_label, src_label;
  MatrixX3f tgt_bary, src_bary;
  const auto tgt_min_z = static_cast<float>(tgt_lm_c.col(2).minCoeff() - options.depth_margin);
  const auto src_min_z = static_cast<float>(src_lm_c.col(2).minCoeff() - options.depth_margin);
  if (device) {
    FX_RETURN_IF_ERROR(kernels::classify(*device, tgt_c, tgt_min_z, xy(tgt_lm_c), st, tgt_label, tgt_bary));
    FX_RETURN_IF_ERROR(kernels::classify(*device, src_c, src_min_z, xy(src_lm_c), st, src_label, src_bary));
  } else {
    ref::classify(tgt_c, tgt_min_z, xy(tgt_lm_c), st, tgt_label, tgt_bary);
    ref::classify(src_c, src_min_z, xy(src_lm_c), st, src_label, src_bary);
  }
  const std::vector<int32_t> tgt_classified = tgt_label, src_classified = src_label;
  report.target_classified = count_labelled(tgt_label);
  report.source_classified = count_labelled(src_label);
  if (report.target_classified == 0)
    return error("target: no vertex lies inside the landmarks' super-triangles (are the landmarks on this mesh?)");
  if (report.source_classified == 0)
    return error("source: no vertex lies inside the landmarks' super-triangles (are the landmarks on this mesh?)");
  if (options.keep_detail) {
    report.detail.target_classified = tgt_label;
    report.detail.target_classify_bary = tgt_bary;
    report.detail.source_classified = src_label;
  }
  timer.lap("classify");

  // 3. KNN relabel.
  const Csr tgt_nbr = vertex_neighbors(target.F, target.num_vertices());
  const Csr src_nbr = vertex_neighbors(source.F, source.num_vertices());
  ref::KnnRelabelStats tk, sk;
  if (device) {
    FX_RETURN_IF_ERROR(kernels::knn_relabel(*device, tgt_label, tgt_nbr, target.V, options.knn_k, &tk));
    FX_RETURN_IF_ERROR(kernels::knn_relabel(*device, src_label, src_nbr, source.V, options.knn_k, &sk));
  } else {
    tk = ref::knn_relabel(tgt_label, tgt_nbr, target.V, options.knn_k);
    sk = ref::knn_relabel(src_label, src_nbr, source.V, options.knn_k);
  }
  report.target_by_knn = tk.by_neighbors;
  report.target_by_nearest = tk.by_nearest;
  report.target_knn_passes = tk.passes;
  report.source_by_knn = sk.by_neighbors;
  report.source_by_nearest = sk.by_nearest;
  report.source_knn_passes = sk.passes;
  timer.lap("knn relabel");
  std::vector<char> tgt_lips_parted(static_cast<size_t>(target.num_vertices()), 0);
  if (options.lip_sides_by_surface > 0) {
    report.target_lip_sides_by_surface =
        lip_sides_by_surface(target, tgt_nbr, target_landmarks, tgt_lm, tgt_c, tgt_lm_c, options.lip_sides_by_surface,
                             tgt_label, &tgt_lips_parted);
    report.source_lip_sides_by_surface = lip_sides_by_surface(source, src_nbr, source_landmarks, src_lm, src_c, src_lm_c,
                                                              options.lip_sides_by_surface, src_label, nullptr);
    timer.lap("lip sides by the surface");
  }

  // 4. Candidate lists. Inside list (r, class), index 2r + class: source triangle t joins it for
  // every region r of its corners (DESIGN §3: a source triangle belongs to every region of its
  // vertices). Outside list of a class, index 2R + class: the triangles with a corner outside
  // every source super-triangle.
  const std::vector<int32_t> tgt_class = vertex_classes(target, target_landmarks);
  const std::vector<int32_t> src_class = vertex_classes(source, source_landmarks);
  const int num_lists = 2 * kNumSuperTriangles + 2;
  std::vector<std::vector<int32_t>> lists(num_lists);
  std::vector<int32_t> class_all[2];
  // Triangles visited in the Morton order of their centroids (ids breaking ties), so that every
  // list comes out in that order (spatial_order) without a sort of its own.
  std::vector<int32_t> all(static_cast<size_t>(source.num_faces()));
  std::iota(all.begin(), all.end(), 0);
  spatial_order(all, centroid_morton(source));
  for (const int32_t t : all) {
    const int32_t c = src_class[source.F(t, 0)];
    class_all[c].push_back(t);
    int32_t seen[3] = {-1, -1, -1};
    bool outside = false;
    for (int k = 0; k < 3; ++k) {
      const int32_t v = source.F(t, k);
      outside = outside || src_classified[v] < 0;
      const int32_t r = src_label[v];
      if (r < 0 || r == seen[0] || r == seen[1]) continue;
      seen[k] = r;
      lists[2 * r + c].push_back(t);
    }
    if (outside) lists[2 * kNumSuperTriangles + c].push_back(t);
  }
  // An empty list falls back to every source triangle of that class (the nearest in the
  // canonical frame decides), and to all triangles when the source has no such class: the wide
  // list of that class below, which its points scan instead (stored once, not once per empty
  // list: most regions hold no triangle of the inner class).
  report.candidates_per_region.assign(kNumSuperTriangles, 0);
  ref::ProjectProblem pr;
  pr.candidates.offsets.assign(1, 0);
  for (int l = 0; l < num_lists; ++l) {
    if (l < 2 * kNumSuperTriangles) report.candidates_per_region[l / 2] += static_cast<int64_t>(lists[l].size());
    pr.candidates.items.insert(pr.candidates.items.end(), lists[l].begin(), lists[l].end());
    pr.candidates.offsets.push_back(static_cast<int32_t>(pr.candidates.items.size()));
  }
  // Wide list of a class, index 2R + 2 + class: every source triangle of that class, for the
  // region fallback (MappingOptions::region_fallback).
  const int wide_list = num_lists;
  for (int c = 0; c < 2; ++c) {
    const std::vector<int32_t>& use = !class_all[c].empty() ? class_all[c] : all;
    pr.candidates.items.insert(pr.candidates.items.end(), use.begin(), use.end());
    pr.candidates.offsets.push_back(static_cast<int32_t>(pr.candidates.items.size()));
  }
  // With lip_sides, each class's wide list once more for the points of an upper-lip region and
  // once for those of a lower-lip region, without the triangles wholly on the other lip: the
  // region fallback must not send a lip point across the mouth (index wide_list + 2 + 2 * class
  // + 0 upper, + 1 lower).
  // Lip side of a region label (unlabelled: neither), and of a source vertex by its label.
  auto label_lip_side = [](int32_t region) { return region >= 0 ? lip_side(region) : 0; };
  auto source_lip_side = [&](int32_t v) { return label_lip_side(src_label[v]); };
  auto wholly_on = [&](int32_t t, int side) {
    for (int k = 0; k < 3; ++k)
      if (source_lip_side(source.F(t, k)) != side) return false;
    return true;
  };
  for (int c = 0; c < 2; ++c)
    for (int side : {1, -1}) {
      const std::vector<int32_t>& use = !class_all[c].empty() ? class_all[c] : all;
      if (options.lip_sides && options.region_fallback)
        for (int32_t t : use) {
          if (!wholly_on(t, -side)) pr.candidates.items.push_back(t);
        }
      pr.candidates.offsets.push_back(static_cast<int32_t>(pr.candidates.items.size()));
    }
  auto wide_list_of = [&](int32_t v, int32_t c) {
    const int side = options.lip_sides ? label_lip_side(tgt_label[v]) : 0;
    if (side == 0) return wide_list + c;
    const int32_t l = wide_list + 2 + 2 * c + (side > 0 ? 0 : 1);
    return pr.candidates.offsets[size_t(l) + 1] > pr.candidates.offsets[size_t(l)] ? l : wide_list + c;
  };
  // The list point v of list l scans: l, or where l is empty the wide list of its class, without
  // the other lip's triangles for a lip point (a region of a closed mouth's inner lips can hold
  // no source triangle: on ICT FaceKit the inner-lip super-triangles are slivers, and the plain
  // wide list sent points of the demo face's lower inner lip onto the upper lip).
  auto scanned_list = [&](int32_t v, int32_t l) { return lists[size_t(l)].empty() ? wide_list_of(v, l % 2) : l; };
  timer.lap("candidate lists");

  // 5. Maps: per region r, target mesh -> canonical target -> (super-triangle r's affine map) ->
  // canonical source -> source mesh; map R is the canonical frames' similarity alone.
  Mapping mapping;
  pr.maps.assign(static_cast<size_t>(kNumSuperTriangles + 1) * ref::kProjectMapStride, 0.0f);
  const Eigen::Matrix4d to_tgt_c = tgt_frame.matrix(), from_src_c = src_frame.inverse().matrix();
  auto store = [&](int index, const Eigen::Matrix4d& full) {
    const Eigen::Matrix3d lin = full.topLeftCorner<3, 3>();
    const Eigen::Matrix3d normal_map = lin.inverse().transpose();
    float* dst = pr.maps.data() + static_cast<size_t>(index) * ref::kProjectMapStride;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 4; ++j) dst[4 * i + j] = static_cast<float>(full(i, j));
      for (int j = 0; j < 3; ++j) dst[12 + 3 * i + j] = static_cast<float>(normal_map(i, j));
    }
  };
  FX_ASSIGN_OR_RETURN(const DisplacementFrame dframe,
                      displacement_frame(src_lm, tgt_lm, options.displacement_scale));
  report.displacement_scale = dframe.scale;
  report.size_ratio = dframe.size_ratio;
  mapping.region_maps.assign(kNumSuperTriangles, (dframe.scale * dframe.rotation).cast<float>());
  for (int r = 0; r < kNumSuperTriangles; ++r) {
    const int a = st(r, 0), b = st(r, 1), c = st(r, 2);
    bool ok_t = false, ok_s = false;
    const Eigen::Matrix3d ft = triangle_frame(tgt_lm_c.row(a).cast<double>(), tgt_lm_c.row(b).cast<double>(),
                                              tgt_lm_c.row(c).cast<double>(), &ok_t);
    const Eigen::Matrix3d fs = triangle_frame(src_lm_c.row(a).cast<double>(), src_lm_c.row(b).cast<double>(),
                                              src_lm_c.row(c).cast<double>(), &ok_s);
    // A degenerate super-triangle (landmarks on a line) has no affine map; the canonical frames
    // already align the faces, so it keeps the identity between them.
    const Eigen::Matrix3d m = ok_t && ok_s ? Eigen::Matrix3d(fs * ft.inverse()) : Eigen::Matrix3d::Identity();
    Eigen::Matrix4d region = Eigen::Matrix4d::Identity();
    region.topLeftCorner<3, 3>() = m;
    region.topRightCorner<3, 1>() =
        src_lm_c.row(a).transpose().cast<double>() - m * tgt_lm_c.row(a).transpose().cast<double>();
    const Eigen::Matrix4d full = from_src_c * region * to_tgt_c;
    store(r, full);
    if (options.displacement_map == DisplacementMap::kAffine)
      mapping.region_maps[r] = full.topLeftCorner<3, 3>().inverse().cast<float>();
  }
  store(kNumSuperTriangles, from_src_c * to_tgt_c);
  // With the thin-plate carry the points arrive already carried (below): one more map, the
  // identity on points and the similarity's normal map on normals, serves every point.
  const bool thin_plate = options.carry != Carry::kSuperTriangles;
  const int carried_map = kNumSuperTriangles + 1;
  if (thin_plate) {
    pr.maps.resize(static_cast<size_t>(carried_map + 1) * ref::kProjectMapStride, 0.0f);
    float* dst = pr.maps.data() + static_cast<size_t>(carried_map) * ref::kProjectMapStride;
    dst[0] = dst[5] = dst[10] = 1;  // point map, rows of 4
    std::copy_n(pr.maps.data() + static_cast<size_t>(kNumSuperTriangles) * ref::kProjectMapStride + 12, 9, dst + 12);
  }
  timer.lap("region maps");

  // 6. Projection.
  pr.points = target.V;
  pr.normals = ref::vertex_normals(target.V, target.F);
  const auto nt = static_cast<size_t>(target.num_vertices());
  pr.list.resize(nt);
  pr.near_map.resize(nt);
  pr.far_map.assign(nt, kNumSuperTriangles);
  pr.blend.resize(nt);
  for (int32_t v = 0; v < target.num_vertices(); ++v) {
    pr.near_map[v] = tgt_label[v];
    if (thin_plate) {
      // A point outside every super-triangle scans the source's outside triangles (both lips'
      // inner sides among them, for a point between the inner-lip landmarks), unless it lies on
      // a lip whose side the surface decides (lip_sides_by_surface: the mesh parts the lips
      // there, as along the cut of a reconstructed closed mouth): then it takes its lip's region.
      // Where the lips are welded the nearest of both lips stays the better guess (on the
      // ground-truth fixture the upper lip hangs over the lower, and the slit's points seen from
      // the front between the inner-lip landmarks are the lower lip's).
      const bool own_region = tgt_classified[v] >= 0 || (tgt_lips_parted[size_t(v)] && label_lip_side(tgt_label[v]) != 0);
      pr.list[v] = scanned_list(v, own_region ? 2 * tgt_label[v] + tgt_class[v] : 2 * kNumSuperTriangles + tgt_class[v]);
      pr.near_map[v] = pr.far_map[v] = carried_map;
      pr.blend[v] = 1;
    } else if (tgt_classified[v] >= 0) {
      pr.list[v] = scanned_list(v, 2 * tgt_label[v] + tgt_class[v]);
      pr.blend[v] = 1;
    } else {
      // Outside every super-triangle: carried by the nearest super-triangle's map (nearest in
      // the canonical frame, depth below the gate counted), faded into the similarity with the
      // distance. Purely geometric, so it does not depend on how the KNN labels spread.
      pr.list[v] = scanned_list(v, 2 * kNumSuperTriangles + tgt_class[v]);
      const Eigen::Vector2d p = tgt_c.row(v).head<2>().cast<double>().transpose();
      double best = std::numeric_limits<double>::infinity();
      for (int r = 0; r < kNumSuperTriangles; ++r) {
        const double d = distance_to_triangle_2d(p, tgt_lm_c.row(st(r, 0)).head<2>().cast<double>().transpose(),
                                                 tgt_lm_c.row(st(r, 1)).head<2>().cast<double>().transpose(),
                                                 tgt_lm_c.row(st(r, 2)).head<2>().cast<double>().transpose());
        if (d < best) {
          best = d;
          pr.near_map[v] = r;
        }
      }
      const double depth = std::max(0.0, double(tgt_min_z) - double(tgt_c(v, 2)));
      const double x = std::sqrt(best * best + depth * depth) / std::max(options.blend_distance, 1e-9);
      pr.blend[v] = static_cast<float>(std::exp(-x * x));
    }
  }
  pr.source_V = source.V;
  pr.source_F = source.F;
  pr.source_normals = ref::triangle_cross_normals(source.V, source.F);
  const double cos = std::clamp(options.normal_cos, 0.0, 1.0);
  pr.cos2 = static_cast<float>(cos * cos);
  pr.detour_factor2 = static_cast<float>(options.detour_factor * options.detour_factor);
  pr.detour_add2 = static_cast<float>(std::pow(options.detour_add / src_frame.scale, 2));
  const Bounds sb = bounds(source.V);
  const double diag = (sb.max - sb.min).cast<double>().norm();
  pr.tie_tolerance = static_cast<float>(std::pow(options.tie_relative * diag, 2));
  if (thin_plate) {
    // The points go into the source by the landmarks' thin-plate splines instead of the
    // super-triangles' affine maps (MappingOptions::carry).
    FX_ASSIGN_OR_RETURN(const LandmarkWarp warp, options.carry == Carry::kThinPlate
                                                     ? LandmarkWarp::inverse_consistent(src_lm, tgt_lm)
                                                     : LandmarkWarp::one_way(src_lm, tgt_lm));
    report.carry_fallbacks = warp.apply_all(pr.points);
  }
  timer.lap("projection set-up");
  auto run_project = [&](const ref::ProjectProblem& problem, ref::ProjectResult& result) -> Status {
    if (device) return kernels::project(*device, problem, result);
    ref::project(problem, result);
    return ok_status();
  };
  // The chunk boxes once, for both passes (the region fallback scans the same lists again).
  if (options.region_fallback) pr.chunks = ref::project_chunks(pr, /*with_corners=*/device == nullptr);
  ref::ProjectResult res;
  FX_RETURN_IF_ERROR(run_project(pr, res));
  timer.lap("project");
  if (options.region_fallback) {
    // The points inside a region's list again, against every source triangle of their class;
    // where the region's nearest is a detour (farther than detour_factor times the nearest of
    // all plus detour_add), the nearest of all wins. On the ground-truth fixture ~2 % of the
    // points (the sides of the jaw, which the XY classification of two differently curved faces
    // puts in different super-triangles) landed 20-58 mm from their true place on the corner of
    // a region that does not reach it. Lips and lids keep their region: across a closed mouth
    // or eye the other side is within millimetres, never a detour.
    // Only a point whose region's nearest is farther than detour_add can be a detour (d^2 >
    // f2 * d_all^2 + add2 needs d^2 > add2): the others keep their region without the scan, with
    // the same result. A point of an empty region list scanned the wide list already.
    std::vector<int32_t> sub;
    for (int32_t v = 0; v < target.num_vertices(); ++v)
      if (pr.list[v] < 2 * kNumSuperTriangles &&
          (res.triangle[v] < 0 || res.distance[v] * res.distance[v] > pr.detour_add2))
        sub.push_back(v);
    // The subset's per-point arrays take the place of all points' for this pass: the source,
    // the lists and their boxes are shared, and copying them would cost more than the scan.
    struct PerPoint {
      MatrixX3f points, normals;
      std::vector<int32_t> list, near_map, far_map;
      std::vector<float> blend;
    } part;
    auto swap_points = [&pr](PerPoint& x) {
      std::swap(pr.points, x.points);
      std::swap(pr.normals, x.normals);
      std::swap(pr.list, x.list);
      std::swap(pr.near_map, x.near_map);
      std::swap(pr.far_map, x.far_map);
      std::swap(pr.blend, x.blend);
    };
    const auto ns = static_cast<Eigen::Index>(sub.size());
    part.points.resize(ns, 3);
    part.normals.resize(ns, 3);
    part.list.resize(sub.size());
    part.near_map.resize(sub.size());
    part.far_map.resize(sub.size());
    part.blend.resize(sub.size());
    for (Eigen::Index i = 0; i < ns; ++i) {
      const int32_t v = sub[size_t(i)];
      part.points.row(i) = pr.points.row(v);
      part.normals.row(i) = pr.normals.row(v);
      part.list[i] = wide_list_of(v, tgt_class[v]);
      part.near_map[i] = pr.near_map[v];
      part.far_map[i] = pr.far_map[v];
      part.blend[i] = pr.blend[v];
    }
    ref::ProjectResult wres;
    swap_points(part);
    const Status wide_status = run_project(pr, wres);
    swap_points(part);
    FX_RETURN_IF_ERROR(wide_status);
    for (Eigen::Index i = 0; i < ns; ++i) {
      const int32_t v = sub[size_t(i)];
      if (wres.triangle[i] < 0) continue;
      const float d = res.distance[v], dw = wres.distance[i];
      if (res.triangle[v] >= 0 && d * d <= pr.detour_factor2 * (dw * dw) + pr.detour_add2) continue;
      res.triangle[v] = wres.triangle[i];
      res.bary.row(v) = wres.bary.row(i);
      res.offset[v] = wres.offset[i];
      res.distance[v] = dw;
      ++report.target_by_fallback;
    }
    timer.lap("region fallback");
  }

  // 7. The mapping.
  mapping.num_source_vertices = source.num_vertices();
  mapping.num_source_triangles = source.num_faces();
  mapping.num_target_vertices = target.num_vertices();
  mapping.source_topology_hash = topology_hash(source);
  mapping.target_topology_hash = topology_hash(target);
  mapping.region = tgt_label;
  mapping.source_triangle = res.triangle;
  mapping.bary = res.bary;
  mapping.offset = res.offset;
  mapping.source_landmarks = source_landmarks;
  if (options.lip_sides) {
    // MappingOptions::lip_sides: a corner on the other lip gives up its weight to the others.
    for (int32_t v = 0; v < target.num_vertices(); ++v) {
      const int side = label_lip_side(tgt_label[v]);
      const int32_t t = mapping.source_triangle[v];
      if (side == 0 || t < 0) continue;
      float kept = 0;
      int own = 0;
      bool other = false;
      for (int k = 0; k < 3; ++k) {
        if (source_lip_side(source.F(t, k)) == -side) {
          other = other || mapping.bary(v, k) != 0;
        } else {
          kept += mapping.bary(v, k);
          ++own;
        }
      }
      if (own == 0) {  // all on the other lip: nothing of its own to take
        ++report.target_lip_points_on_other_lip;
        continue;
      }
      if (!other) continue;
      // The foot point on the other lip's edge (its own corners' weights 0): their corners.
      for (int k = 0; k < 3; ++k)
        mapping.bary(v, k) = source_lip_side(source.F(t, k)) == -side ? 0.0f
                             : kept > 0                             ? mapping.bary(v, k) / kept
                                                                    : 1.0f / float(own);
      ++report.target_lip_sides_kept;
    }
  }
  std::vector<char> taken(static_cast<size_t>(target.num_vertices()), 0);
  const Csr src_inc = vertex_faces(source.F, source.num_vertices());
  for (int i = 0; i < kNumLandmarks; ++i) {
    const SurfacePoint& p = target_landmarks.points[i];
    // Only a landmark given as a vertex pins it. A surface point (found on a render, or the
    // closest point to a position) is no vertex's, even when it falls on one: pinning the
    // nearest corner would move it by the landmark's displacement however far it is, and on a
    // face whose inner lips are missing the closest point to an upper-lip landmark can be a
    // lower-lip vertex. Those vertices keep their projection.
    const int32_t v = p.vertex;
    if (v < 0) continue;
    if (taken[v]) continue;  // two landmarks on one vertex: the first keeps it
    taken[v] = 1;
    mapping.landmark_target_vertex.push_back(v);
    mapping.landmark_index.push_back(i);
    if (!options.snap_landmarks) continue;
    const SurfacePoint& s = source_landmarks.points[i];
    if (s.vertex >= 0) {
      if (src_inc.size(s.vertex) == 0) continue;
      const int32_t t = src_inc.items[src_inc.offsets[s.vertex]];
      mapping.source_triangle[v] = t;
      for (int k = 0; k < 3; ++k) mapping.bary(v, k) = source.F(t, k) == s.vertex ? 1.0f : 0.0f;
    } else {
      mapping.source_triangle[v] = s.triangle;
      mapping.bary.row(v) = s.bary.transpose();
    }
    mapping.offset[v] = 0;
  }
  timer.lap("mapping");

  report.points_per_region.assign(kNumSuperTriangles, 0);
  for (int32_t r : tgt_label) ++report.points_per_region[r];
  report.target_inner = std::count(tgt_class.begin(), tgt_class.end(), 1);
  double sum = 0, mx = 0;
  for (float d : res.distance) {
    sum += d;
    mx = std::max(mx, static_cast<double>(d));
  }
  report.mean_distance = res.distance.empty() ? 0 : sum / static_cast<double>(res.distance.size());
  report.max_distance = mx;
  report.total_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  if (options.keep_detail) {
    report.detail.target_labels = tgt_label;
    report.detail.source_labels = src_label;
    report.detail.target_class = tgt_class;
    report.detail.source_class = src_class;
    report.detail.problem = std::move(pr);
    report.detail.projection = std::move(res);
    report.detail.target_canonical = tgt_c;
    report.detail.source_canonical = src_c;
  }
  return mapping;
}

std::string MappingReport::format(bool per_region) const {
  std::string s;
  char line[256];
  auto add = [&](const char* fmt, auto... args) {
    std::snprintf(line, sizeof(line), fmt, args...);
    s += line;
  };
  auto pct = [](int64_t a, int64_t b) { return b ? 100.0 * double(a) / double(b) : 0.0; };
  add("device: %s\n", device.c_str());
  add("source: %lld vertices, %lld triangles; target: %lld vertices (%lld in inner parts)\n",
      (long long)(source_vertices + source_seam_copies), (long long)source_triangles, (long long)(target_vertices + target_seam_copies),
      (long long)target_inner);
  if (target_seam_copies > 0)
    add("target seam copies welded: %lld (the target's counts here are of its %lld welded vertices)\n",
        (long long)target_seam_copies, (long long)target_vertices);
  if (source_seam_copies > 0)
    add("source seam copies welded: %lld (the source's counts here are of its %lld welded vertices)\n",
        (long long)source_seam_copies, (long long)source_vertices);
  add("coverage (target vertices inside a super-triangle): %.1f %% (%lld)\n", 100 * coverage(),
      (long long)target_classified);
  add("target labelled by KNN: %lld (%.1f %%, %d passes), by nearest labelled point: %lld (%.1f %%)\n",
      (long long)target_by_knn, pct(target_by_knn, target_vertices), target_knn_passes, (long long)target_by_nearest,
      pct(target_by_nearest, target_vertices));
  add("target points whose region was a detour (nearest of their class taken): %lld (%.1f %%)\n",
      (long long)target_by_fallback, pct(target_by_fallback, target_vertices));
  add("source: classified %lld (%.1f %%), by KNN %lld (%d passes), by nearest %lld\n", (long long)source_classified,
      pct(source_classified, source_vertices), (long long)source_by_knn, source_knn_passes,
      (long long)source_by_nearest);
  add("target lip points kept off the other lip's corners: %lld\n", (long long)target_lip_sides_kept);
  add("target lip points left on a source triangle wholly on the other lip: %lld\n",
      (long long)target_lip_points_on_other_lip);
  add("lip vertices the surface moved to the other lip: target %lld, source %lld\n",
      (long long)target_lip_sides_by_surface, (long long)source_lip_sides_by_surface);
  if (carry_fallbacks > 0)
    add("target points the inverse-consistent carry could not invert (carried one way): %lld\n",
        (long long)carry_fallbacks);
  add("projection distance (source units): mean %.4f, max %.4f\n", mean_distance, max_distance);
  add("face size ratio (target / source, RMS spread of landmarks 17-47): %.4f; displacements scaled by %.4f\n", size_ratio,
      displacement_scale);
  if (per_region && !points_per_region.empty()) {
    s += "points per region (region: target points / source candidate triangles):\n";
    for (size_t r = 0; r < points_per_region.size(); ++r) {
      add("  %2zu: %6lld / %6lld%s", r, (long long)points_per_region[r],
          (long long)(r < candidates_per_region.size() ? candidates_per_region[r] : 0), r % 4 == 3 ? "\n" : "");
    }
    if (points_per_region.size() % 4 != 0) s += "\n";
  }
  s += "time per step (ms):";
  for (const StepTime& t : steps) add(" %s %.1f;", t.name.c_str(), t.ms);
  add(" total %.1f\n", total_ms);
  return s;
}

}  // namespace facexfer::mapping
