#include "host/mapping/remesh.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <unordered_map>

#include "cpu_reference/project.h"
#include "host/io/landmarks_json.h"
#include "host/io/obj.h"
#include "host/io/rig.h"

namespace facexfer::mapping {

namespace {

// Möller-Trumbore; returns the ray parameter (> 0) or -1, and the barycentrics of the hit.
double intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& a,
                 const Eigen::Vector3d& b, const Eigen::Vector3d& c, Eigen::Vector3d* bary) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a, p = d.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-18) return -1;
  const double inv = 1.0 / det;
  const Eigen::Vector3d s = o - a;
  const double u = s.dot(p) * inv;
  if (u < 0 || u > 1) return -1;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = d.dot(q) * inv;
  if (v < 0 || u + v > 1) return -1;
  const double t = e2.dot(q) * inv;
  if (t <= 0) return -1;
  *bary = {1 - u - v, u, v};
  return t;
}

}  // namespace

Result<Remeshed> remesh_by_rays(const Mesh& mesh, const std::vector<char>& keep, const RemeshOptions& o) {
  std::vector<int32_t> tris;
  for (int32_t t = 0; t < mesh.num_faces(); ++t)
    if (keep.empty() || keep[t]) tris.push_back(t);
  if (tris.empty()) return error("remesh: no triangle to sample");
  Eigen::Vector3d center = o.center.cast<double>();
  if (o.auto_center) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    for (int32_t t : tris)
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d p = mesh.V.row(mesh.F(t, k)).cast<double>();
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
    center = 0.5 * (lo + hi);
  }
  // Per triangle: its corners' direction bounds in (azimuth, sine) space would cull rays; the
  // brute force over all kept triangles is fast enough for test-sized grids and has no edge cases.
  const int na = o.azimuth_steps, ne = o.elevation_steps;
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> jitter(-o.jitter, o.jitter);
  std::vector<int32_t> vertex_of(static_cast<size_t>(na) * ne, -1);
  std::vector<Eigen::Vector3f> positions;
  Remeshed out;
  std::vector<Eigen::Vector3f> barys;
  const double pi = 3.14159265358979323846;
  for (int j = 0; j < ne; ++j)
    for (int i = 0; i < na; ++i) {
      const double az = -pi + (i + 0.5 + jitter(rng)) * (2 * pi / na);
      const double s = o.min_sin + (j + 0.5 + jitter(rng)) * ((o.max_sin - o.min_sin) / ne);
      const double c = std::sqrt(std::max(0.0, 1 - s * s));
      const Eigen::Vector3d d(c * std::sin(az), s, c * std::cos(az));
      double best = -1;
      int32_t best_t = -1;
      Eigen::Vector3d best_b = Eigen::Vector3d::Zero();
      for (int32_t t : tris) {
        Eigen::Vector3d b = Eigen::Vector3d::Zero();
        const double h = intersect(center, d, mesh.V.row(mesh.F(t, 0)).cast<double>(),
                                   mesh.V.row(mesh.F(t, 1)).cast<double>(), mesh.V.row(mesh.F(t, 2)).cast<double>(), &b);
        if (h > best) {
          best = h;
          best_t = t;
          best_b = b;
        }
      }
      if (best_t < 0) continue;
      vertex_of[static_cast<size_t>(j) * na + i] = static_cast<int32_t>(positions.size());
      positions.push_back((center + best * d).cast<float>());
      out.true_triangle.push_back(best_t);
      barys.push_back(best_b.cast<float>());
    }
  if (positions.size() < 3) return error("remesh: fewer than 3 rays hit the surface");
  std::vector<Eigen::Vector3i> faces;
  for (int j = 0; j + 1 < ne; ++j)
    for (int i = 0; i < na; ++i) {
      const int i1 = (i + 1) % na;
      const int32_t a = vertex_of[j * na + i], b = vertex_of[j * na + i1], c = vertex_of[(j + 1) * na + i1],
                    d = vertex_of[(j + 1) * na + i];
      if (a < 0 || b < 0 || c < 0 || d < 0) continue;
      faces.emplace_back(a, b, c);
      faces.emplace_back(a, c, d);
    }
  // A hit none of whose grid cells has four hits is on no triangle: dropped, as a scanner's
  // mesh has no loose points (and Blender's OBJ importer would drop it, so that the peer's
  // output could not be compared vertex by vertex).
  std::vector<int32_t> new_index(positions.size(), -1);
  for (const Eigen::Vector3i& f : faces)
    for (int k = 0; k < 3; ++k) new_index[static_cast<size_t>(f(k))] = 0;
  int32_t kept = 0;
  for (int32_t& x : new_index)
    if (x == 0) x = kept++;
  if (kept < 3) return error("remesh: no grid cell has all four rays on the surface");
  for (Eigen::Vector3i& f : faces)
    for (int k = 0; k < 3; ++k) f(k) = new_index[static_cast<size_t>(f(k))];
  Mesh& m = out.mesh;
  m.V.resize(kept, 3);
  out.true_bary.resize(kept, 3);
  std::vector<int32_t> true_triangle(static_cast<size_t>(kept));
  for (size_t v = 0; v < positions.size(); ++v) {
    const int32_t nv = new_index[v];
    if (nv < 0) continue;
    m.V.row(nv) = positions[v].transpose();
    out.true_bary.row(nv) = barys[v].transpose();
    true_triangle[static_cast<size_t>(nv)] = out.true_triangle[v];
  }
  out.true_triangle = std::move(true_triangle);
  m.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) m.F.row(static_cast<Eigen::Index>(f)) = faces[f].transpose();
  m.face_polygon.resize(faces.size());
  m.polygon_sizes.assign(faces.size(), 3);
  for (size_t f = 0; f < faces.size(); ++f) m.face_polygon[f] = static_cast<int32_t>(f);
  return out;
}

Landmarks landmarks_at(const Mesh& mesh, const MatrixX3f& positions) {
  Landmarks lm;
  const MatrixX3f n = ref::triangle_cross_normals(mesh.V, mesh.F);
  for (Eigen::Index i = 0; i < positions.rows(); ++i) {
    const Eigen::Vector3f p = positions.row(i);
    float best = std::numeric_limits<float>::infinity();
    SurfacePoint sp;
    for (int32_t t = 0; t < mesh.num_faces(); ++t) {
      if (n.row(t).squaredNorm() == 0) continue;
      Eigen::Vector3f b;
      const Eigen::Vector3f q = ref::closest_point_on_triangle(p, mesh.V.row(mesh.F(t, 0)), mesh.V.row(mesh.F(t, 1)),
                                                               mesh.V.row(mesh.F(t, 2)), &b);
      const float d = (q - p).squaredNorm();
      if (d < best) {
        best = d;
        sp.triangle = t;
        sp.bary = b;
      }
    }
    lm.points.push_back(sp);
  }
  return lm;
}

Result<Rig> make_ict_person(const std::filesystem::path& ict_folder, const std::vector<float>& weights) {
  Rig person;
  FX_ASSIGN_OR_RETURN(person.neutral, io::read_obj(ict_folder / "generic_neutral_mesh.obj"));
  FX_ASSIGN_OR_RETURN(person.landmarks, io::read_landmarks_json(ict_folder / "vertex_indices.json", person.neutral));
  FX_ASSIGN_OR_RETURN(io::ShapeSet ids, io::load_ict_identities(ict_folder));
  if (weights.size() > ids.deltas.size())
    return error("make_ict_person: " + std::to_string(weights.size()) + " weights but " +
                 std::to_string(ids.deltas.size()) + " identity modes");
  for (size_t k = 0; k < weights.size(); ++k) person.neutral.V += weights[k] * ids.deltas[k];
  return person;
}

MatrixX3f surface_points(const Mesh& mesh, const std::vector<int32_t>& triangle, const MatrixX3f& bary) {
  MatrixX3f out(static_cast<Eigen::Index>(triangle.size()), 3);
  for (Eigen::Index i = 0; i < out.rows(); ++i) {
    const int32_t t = triangle[i];
    out.row(i) = bary(i, 0) * mesh.V.row(mesh.F(t, 0)) + bary(i, 1) * mesh.V.row(mesh.F(t, 1)) +
                 bary(i, 2) * mesh.V.row(mesh.F(t, 2));
  }
  return out;
}

// invert_truth: an image whose longest edge is this many times the images' mean edge or more.
constexpr float kTornImage = 16;

TruthInverse invert_truth(const Mesh& original, const Mesh& resampled, const std::vector<int32_t>& true_triangle,
                          const MatrixX3f& true_bary, float relative) {
  TruthInverse out;
  const Eigen::Index nv = original.num_vertices();
  out.triangle.assign(static_cast<size_t>(nv), -1);
  out.bary.setZero(nv, 3);
  const Eigen::Index nf = resampled.num_faces();
  if (nf == 0 || nv == 0) return out;
  // The resampled vertices' true places; a vertex without one (triangle -1, as a mapping has for
  // a point with no candidate) gives the triangles at it no image.
  const Eigen::Index nr = static_cast<Eigen::Index>(true_triangle.size());
  std::vector<char> placed(static_cast<size_t>(nr), 0);
  std::vector<int32_t> safe_triangle(true_triangle);
  for (Eigen::Index u = 0; u < nr; ++u) {
    placed[size_t(u)] = true_triangle[size_t(u)] >= 0 && true_triangle[size_t(u)] < original.num_faces();
    if (!placed[size_t(u)]) safe_triangle[size_t(u)] = 0;
  }
  const MatrixX3f image = surface_points(original, safe_triangle, true_bary);  // resampled vertices on original
  auto has_image = [&](Eigen::Index f) {
    for (int k = 0; k < 3; ++k) {
      const int32_t u = resampled.F(f, k);
      if (u < 0 || u >= nr || !placed[size_t(u)]) return false;
    }
    return true;
  };
  // Each image's reach: `relative` times its longest edge.
  std::vector<float> reach(static_cast<size_t>(nf), -1.0f);
  double edge = 0;
  int64_t imaged = 0;
  for (Eigen::Index f = 0; f < nf; ++f) {
    if (!has_image(f)) continue;
    ++imaged;
    float longest = 0;
    for (int k = 0; k < 3; ++k) {
      const float e = (image.row(resampled.F(f, k)) - image.row(resampled.F(f, (k + 1) % 3))).norm();
      longest = std::max(longest, e);
      edge += e;
    }
    reach[size_t(f)] = relative * longest;
  }
  if (imaged == 0) return out;
  const float mean_edge = float(edge / (3.0 * double(imaged)));
  // An image far longer than the others is a tear (corners that land far apart), no place.
  for (Eigen::Index f = 0; f < nf; ++f)
    if (reach[size_t(f)] > relative * kTornImage * mean_edge) reach[size_t(f)] = -1;
  // A uniform grid of cells about the images' mean edge length, each listing the images whose
  // box (grown by its reach) meets it: an original vertex tests the images of its own cell.
  const float cell = std::max(mean_edge, 1e-6f);
  const Eigen::Vector3f lo = original.V.colwise().minCoeff();
  auto coord = [&](float x, int a) { return static_cast<int64_t>(std::floor((x - lo(a)) / cell)) + 4; };
  auto key = [](int64_t x, int64_t y, int64_t z) { return (x * 1048576 + y) * 1048576 + z; };
  std::unordered_map<int64_t, std::vector<int32_t>> cells;
  for (Eigen::Index f = 0; f < nf; ++f) {
    if (reach[size_t(f)] < 0) continue;  // no image
    Eigen::Vector3f bmin = image.row(resampled.F(f, 0)), bmax = bmin;
    for (int k = 1; k < 3; ++k) {
      bmin = bmin.cwiseMin(image.row(resampled.F(f, k)).transpose());
      bmax = bmax.cwiseMax(image.row(resampled.F(f, k)).transpose());
    }
    bmin.array() -= reach[size_t(f)];
    bmax.array() += reach[size_t(f)];
    for (int64_t x = coord(bmin.x(), 0); x <= coord(bmax.x(), 0); ++x)
      for (int64_t y = coord(bmin.y(), 1); y <= coord(bmax.y(), 1); ++y)
        for (int64_t z = coord(bmin.z(), 2); z <= coord(bmax.z(), 2); ++z)
          cells[key(x, y, z)].push_back(static_cast<int32_t>(f));  // increasing ids in each cell
  }
  for (Eigen::Index v = 0; v < nv; ++v) {
    const Eigen::Vector3f p = original.V.row(v);
    const auto it = cells.find(key(coord(p.x(), 0), coord(p.y(), 1), coord(p.z(), 2)));
    if (it == cells.end()) continue;
    float best = std::numeric_limits<float>::infinity();
    for (int32_t f : it->second) {
      const Eigen::Vector3f a = image.row(resampled.F(f, 0)), b = image.row(resampled.F(f, 1)),
                            c = image.row(resampled.F(f, 2));
      if ((b - a).cross(c - a).squaredNorm() == 0) continue;  // a degenerate image
      Eigen::Vector3f bary;
      const float d = (ref::closest_point_on_triangle(p, a, b, c, &bary) - p).norm();
      if (d <= reach[size_t(f)] && d < best) {  // ids increase: the first of equals is the lowest
        best = d;
        out.triangle[static_cast<size_t>(v)] = f;
        out.bary.row(v) = bary.transpose();
      }
    }
    if (out.triangle[static_cast<size_t>(v)] >= 0) ++out.covered;
  }
  return out;
}

}  // namespace facexfer::mapping
