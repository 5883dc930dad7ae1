#include "host/transfer/mouth_cut.h"

#include "host/mesh/weld.h"

#include <algorithm>
#include <functional>
#include <limits>
#include <numeric>
#include <queue>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "host/mapping/build_mapping.h"
#include "host/mesh/adjacency.h"

namespace facexfer::transfer {

namespace {

uint64_t edge_key(int32_t a, int32_t b) {
  if (a > b) std::swap(a, b);
  return (static_cast<uint64_t>(static_cast<uint32_t>(a)) << 32) | static_cast<uint32_t>(b);
}

// The vertices of the shortest way along edges from `from` to `to` (both included), leaving out
// the edges in `barred`; empty when `to` cannot be reached.
std::vector<int32_t> shortest_path(const Csr& nbr, const MatrixX3f& V, int32_t from, int32_t to,
                                   const std::unordered_set<uint64_t>& barred) {
  std::vector<float> d(static_cast<size_t>(V.rows()), std::numeric_limits<float>::infinity());
  std::vector<int32_t> prev(static_cast<size_t>(V.rows()), -1);
  using Item = std::pair<float, int32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  d[size_t(from)] = 0;
  queue.push({0.0f, from});
  while (!queue.empty()) {
    const auto [du, u] = queue.top();
    queue.pop();
    if (u == to) break;
    if (du > d[size_t(u)]) continue;
    for (int32_t k = nbr.offsets[u]; k < nbr.offsets[u + 1]; ++k) {
      const int32_t v = nbr.items[k];
      if (barred.count(edge_key(u, v))) continue;
      const float dv = du + (V.row(u) - V.row(v)).norm();
      if (dv < d[size_t(v)]) {
        d[size_t(v)] = dv;
        prev[size_t(v)] = u;
        queue.push({dv, v});
      }
    }
  }
  std::vector<int32_t> path;
  if (!(d[size_t(to)] < std::numeric_limits<float>::infinity())) return path;
  for (int32_t v = to; v >= 0; v = prev[size_t(v)]) path.push_back(v);
  std::reverse(path.begin(), path.end());
  return path;
}

int32_t nearest_vertex(const MatrixX3f& V, const Eigen::Vector3f& p) {
  Eigen::Index best = 0;
  (V.rowwise() - p.transpose()).rowwise().squaredNorm().minCoeff(&best);
  return static_cast<int32_t>(best);
}

}  // namespace

MatrixX3f with_copies(const MatrixX3f& field, const std::vector<int32_t>& copied_from) {
  MatrixX3f out(field.rows() + static_cast<Eigen::Index>(copied_from.size()), 3);
  out.topRows(field.rows()) = field;
  for (size_t k = 0; k < copied_from.size(); ++k) out.row(field.rows() + Eigen::Index(k)) = field.row(copied_from[k]);
  return out;
}

namespace {

// The copies out.copied_from names (copy_of: original -> copy), appended to out.mesh after the
// mesh's own vertices, each at its original's place, with its colour and groups.
void append_copies(MouthCut& out, const Mesh& mesh, const std::unordered_map<int32_t, int32_t>& copy_of) {
  out.mesh.V = with_copies(mesh.V, out.copied_from);
  if (mesh.has_colors()) out.mesh.C = with_copies(mesh.C, out.copied_from);
  for (VertexGroup& g : out.mesh.groups) {
    const size_t n0 = g.vertices.size();
    for (size_t k = 0; k < n0; ++k)
      if (auto it = copy_of.find(g.vertices[k]); it != copy_of.end()) g.vertices.push_back(it->second);
    std::sort(g.vertices.begin(), g.vertices.end());
  }
}

}  // namespace

bool lips_parted(const Mesh& mesh, const Landmarks& landmarks, const Csr& neighbors) {
  if (landmarks.points.size() != static_cast<size_t>(kNumLandmarks)) return false;
  auto pos = [&](int i) { return landmark_position(mesh, landmarks.points[size_t(i)]); };
  const float width = (pos(60) - pos(64)).norm();
  if (!(width > 0)) return false;
  // Between 62's vertex and 66's (landmark_vertex), or between the seeds of mapping::lip_seeds,
  // which lie on their own lips where 62 and 66 sit on one lip's rim (the Jeeliz boy's two are one
  // vertex on the upper lip, while its mesh parts the lips: 35 units round the corner from one
  // lip to the other on a 27-unit mouth).
  auto apart = [&](int32_t a, int32_t b) {
    if (a < 0 || b < 0 || a == b) return false;
    const std::vector<float> d = edge_path_distances(neighbors, mesh.V, {a}, 2 * width);
    return !(d[size_t(b)] <= 0.5f * width);
  };
  return apart(landmark_vertex(mesh, landmarks.points[62]), landmark_vertex(mesh, landmarks.points[66])) ||
         mapping::lip_seeds(mesh, landmarks, neighbors).parted;
}

namespace {
// A mesh in pieces (seam copies, host/mesh/weld.h) as one surface, for the ways along its edges:
// the welded mesh (its polygons kept, for the barred diagonals) and the landmarks on it.
struct WeldedFace {
  Weld weld;
  Mesh mesh;
  Landmarks landmarks;
};
WeldedFace welded_face(const Mesh& mesh, const Landmarks& landmarks) {
  WeldedFace w;
  w.weld = weld_coincident(mesh);
  if (w.weld.copies() == 0) return w;
  w.mesh = w.weld.welded(mesh);
  w.mesh.face_polygon = mesh.face_polygon;
  w.mesh.polygon_sizes = mesh.polygon_sizes;
  w.landmarks = landmarks;
  for (SurfacePoint& p : w.landmarks.points)
    if (p.vertex >= 0) p.vertex = w.weld.to_welded[size_t(p.vertex)];
  return w;
}

Result<MouthCut> cut_one_surface(const Mesh& mesh, const Landmarks& landmarks);
}  // namespace

bool lips_parted(const Mesh& mesh, const Landmarks& landmarks) {
  // A mesh in pieces parts nothing along its seams: the lips are read on the welded surface.
  const WeldedFace w = welded_face(mesh, landmarks);
  if (w.weld.copies() > 0 && landmarks.points.size() == static_cast<size_t>(kNumLandmarks))
    return lips_parted(w.mesh, w.landmarks, vertex_neighbors(w.mesh.F, w.mesh.num_vertices()));
  return lips_parted(mesh, landmarks, vertex_neighbors(mesh.F, mesh.num_vertices()));
}

Result<MouthCut> cut_mouth(const Mesh& mesh, const Landmarks& landmarks) {
  if (landmarks.points.size() != static_cast<size_t>(kNumLandmarks))
    return error("cutting the mouth needs the 68 landmarks of the target");
  const WeldedFace w = welded_face(mesh, landmarks);
  if (w.weld.copies() == 0) return cut_one_surface(mesh, landmarks);
  // A mesh in pieces: the cut runs along the welded surface (the pieces' borders are no cut),
  // and each triangle's corner on the cut's lower side takes a copy of its own vertex where that
  // vertex also serves the upper side (a piece holding both lips), or keeps it where it does not.
  FX_ASSIGN_OR_RETURN(const MouthCut c, cut_one_surface(w.mesh, w.landmarks));
  MouthCut out;
  out.mesh = mesh;
  out.landmarks = landmarks;
  out.already_open = c.already_open;
  if (c.already_open) return out;
  const auto nw = static_cast<int32_t>(w.mesh.num_vertices());
  const int64_t nv = mesh.num_vertices();
  // Our vertices at an upper-side corner of a cut vertex (the cut's originals, in welded ids).
  std::vector<char> upper(static_cast<size_t>(nv), 0);
  std::vector<char> on_cut(static_cast<size_t>(nw), 0);
  std::unordered_map<int32_t, int32_t> upper_of;  // a cut vertex (welded ids) -> an upper-side vertex of ours
  for (const int32_t p : c.copied_from) on_cut[size_t(p)] = 1;
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t)
    for (int k = 0; k < 3; ++k)
      if (c.mesh.F(t, k) < nw && on_cut[size_t(c.mesh.F(t, k))]) {
        upper[size_t(mesh.F(t, k))] = 1;
        upper_of.emplace(c.mesh.F(t, k), mesh.F(t, k));  // the first upper-side vertex of ours there
      }
  std::unordered_map<int32_t, int32_t> copy_of;        // original vertex -> its lower-side copy
  std::unordered_map<int32_t, int32_t> lower_of_cut;   // the cut's copy (welded ids) -> a lower vertex of ours
  std::vector<char> lower(static_cast<size_t>(nv), 0);
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int32_t x = c.mesh.F(t, k);
      if (x < nw) continue;
      const int32_t v = mesh.F(t, k);
      int32_t mine = v;
      if (upper[size_t(v)]) {
        auto [it, fresh] = copy_of.emplace(v, static_cast<int32_t>(nv + static_cast<int64_t>(out.copied_from.size())));
        if (fresh) out.copied_from.push_back(v);
        mine = it->second;
      } else {
        lower[size_t(v)] = 1;
      }
      out.mesh.F(t, k) = mine;
      lower_of_cut.emplace(x, mine);
    }
  append_copies(out, mesh, copy_of);
  for (int32_t v = 0; v < nv; ++v)
    if (lower[size_t(v)]) out.lower_side.push_back(v);
  for (size_t k = 0; k < out.copied_from.size(); ++k) out.lower_side.push_back(static_cast<int32_t>(nv + int64_t(k)));
  for (int32_t p : c.path) out.path.push_back(w.weld.first[size_t(p)]);
  for (int32_t p : c.uncut) out.uncut.push_back(w.weld.first[size_t(p)]);
  // The inner-lip landmarks where the cut put them: a triangle's corner stays that corner (the
  // triangles are the same, row for row); a vertex becomes one of ours at that place and side.
  for (size_t i = 0; i < out.landmarks.points.size(); ++i) {
    const SurfacePoint& cp = c.landmarks.points[i];
    SurfacePoint& op = out.landmarks.points[i];
    if (cp.vertex < 0) {
      if (cp.triangle != landmarks.points[i].triangle || cp.bary != landmarks.points[i].bary) op = cp;
      continue;
    }
    if (cp.vertex >= nw) {
      op = SurfacePoint{};
      op.vertex = lower_of_cut.count(cp.vertex) ? lower_of_cut[cp.vertex] : landmarks.points[i].vertex;
    } else if (landmarks.points[i].vertex < 0 || w.weld.to_welded[size_t(landmarks.points[i].vertex)] != cp.vertex ||
               (upper_of.count(cp.vertex) && !upper[size_t(landmarks.points[i].vertex)])) {
      // Moved onto the cut's upper side: one of our vertices there, not a lower piece's copy.
      op = SurfacePoint{};
      op.vertex = upper_of.count(cp.vertex) ? upper_of[cp.vertex] : w.weld.first[size_t(cp.vertex)];
    }
  }
  return out;
}

namespace {
Result<MouthCut> cut_one_surface(const Mesh& mesh, const Landmarks& landmarks) {
  if (landmarks.points.size() != static_cast<size_t>(kNumLandmarks))
    return error("cutting the mouth needs the 68 landmarks of the target");
  if (mesh.num_faces() == 0) return error("cutting the mouth: the mesh has no triangles");
  MouthCut out;
  out.mesh = mesh;
  out.landmarks = landmarks;
  const MatrixX3f& V = mesh.V;
  auto pos = [&](int i) { return landmark_position(mesh, landmarks.points[size_t(i)]); };
  auto vertex_at = [&](int i) { return landmark_vertex(mesh, landmarks.points[size_t(i)]); };
  const Csr nbr = vertex_neighbors(mesh.F, mesh.num_vertices());
  const float width = (pos(60) - pos(64)).norm();
  if (!(width > 0)) return error("cutting the mouth: the mouth corners (landmarks 60 and 64) coincide");
  if (lips_parted(mesh, landmarks, nbr)) {
    out.already_open = true;
    return out;
  }

  // Waypoints: the corners, and the vertices nearest the middles of the facing inner lips.
  const int32_t corner_a = vertex_at(60), corner_b = vertex_at(64);
  std::vector<int32_t> way = {corner_a};
  for (const auto& [u, l] : {std::pair{61, 67}, std::pair{62, 66}, std::pair{63, 65}})
    way.push_back(nearest_vertex(V, 0.5f * (pos(u) + pos(l))));
  way.push_back(corner_b);
  // A polygon's own diagonal (two triangles of one quad or n-gon) may not be cut: the polygon
  // would lose its corners' identity.
  std::unordered_set<uint64_t> barred;
  if (mesh.face_polygon.size() == static_cast<size_t>(mesh.num_faces())) {
    std::unordered_map<uint64_t, int32_t> owner;
    for (Eigen::Index t = 0; t < mesh.F.rows(); ++t)
      for (int k = 0; k < 3; ++k) {
        const uint64_t e = edge_key(mesh.F(t, k), mesh.F(t, (k + 1) % 3));
        auto [it, fresh] = owner.emplace(e, mesh.face_polygon[size_t(t)]);
        if (!fresh && it->second == mesh.face_polygon[size_t(t)]) barred.insert(e);
      }
  }
  std::vector<int32_t>& path = out.path;
  for (size_t k = 0; k + 1 < way.size(); ++k) {
    if (way[k] == way[k + 1]) continue;
    const std::vector<int32_t> leg = shortest_path(nbr, V, way[k], way[k + 1], barred);
    if (leg.empty()) return error("cutting the mouth: no way along the mesh's edges between the inner lips' landmarks");
    path.insert(path.end(), path.empty() ? leg.begin() : leg.begin() + 1, leg.end());
  }
  {
    std::vector<int32_t> sorted = path;
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end() || path.size() < 3)
      return error("cutting the mouth: the inner lips' way along the edges crosses itself (" +
                   std::to_string(path.size()) + " vertices)");
  }

  // Each inner path vertex's triangles fall into two sides of the path: joined across their
  // edges from it, but not across the path's own two edges.
  const Csr faces = vertex_faces(mesh.F, mesh.num_vertices());
  const Eigen::Vector3f up = (pos(51) - pos(57)).normalized();
  std::vector<std::pair<int32_t, int32_t>> lower_corners;  // (triangle, corner) taking the copy
  std::vector<int32_t> cut_here;                            // the path vertices that get a copy
  for (size_t i = 1; i + 1 < path.size(); ++i) {
    const int32_t p = path[i], before = path[i - 1], after = path[i + 1];
    const int32_t f0 = faces.offsets[p], nf = faces.size(p);
    std::vector<int32_t> group(static_cast<size_t>(nf));
    std::iota(group.begin(), group.end(), 0);
    std::function<int32_t(int32_t)> root = [&](int32_t a) { return group[size_t(a)] == a ? a : group[size_t(a)] = root(group[size_t(a)]); };
    std::unordered_map<int32_t, int32_t> first_with;  // other corner -> first local triangle with the edge (p, it)
    for (int32_t j = 0; j < nf; ++j) {
      const int32_t t = faces.items[size_t(f0 + j)];
      for (int k = 0; k < 3; ++k) {
        const int32_t x = mesh.F(t, k);
        if (x == p || x == before || x == after) continue;
        auto [it, fresh] = first_with.emplace(x, j);
        if (!fresh) group[size_t(root(j))] = root(it->second);
      }
    }
    std::unordered_map<int32_t, std::pair<double, int>> side;  // root -> (sum of heights, count)
    for (int32_t j = 0; j < nf; ++j) {
      const int32_t t = faces.items[size_t(f0 + j)];
      const Eigen::Vector3f c = (V.row(mesh.F(t, 0)) + V.row(mesh.F(t, 1)) + V.row(mesh.F(t, 2))) / 3.0f;
      auto& s = side[root(j)];
      s.first += double((c - V.row(p).transpose()).dot(up));
      ++s.second;
    }
    if (side.size() != 2) {
      // On a hole's border (a scan's gap near a mouth corner) or a non-manifold vertex the fan
      // does not split in two: the cut passes through it, uncopied.
      out.uncut.push_back(p);
      continue;
    }
    cut_here.push_back(p);
    auto a = side.begin(), b = std::next(a);
    const int32_t lower = a->second.first / a->second.second < b->second.first / b->second.second ? a->first : b->first;
    for (int32_t j = 0; j < nf; ++j) {
      if (root(j) != lower) continue;
      const int32_t t = faces.items[size_t(f0 + j)];
      for (int k = 0; k < 3; ++k)
        if (mesh.F(t, k) == p) lower_corners.emplace_back(t, k);
    }
  }

  // The copies: appended, each at its original's place, with its colour and groups.
  const int64_t nv = mesh.num_vertices();
  std::unordered_map<int32_t, int32_t> copy_of;
  if (cut_here.empty())
    return error("cutting the mouth: no vertex along the inner lips has triangles on both sides of the cut");
  for (int32_t p : cut_here) {
    copy_of[p] = static_cast<int32_t>(nv + static_cast<int64_t>(out.copied_from.size()));
    out.copied_from.push_back(p);
  }
  for (const auto& [t, k] : lower_corners) out.mesh.F(t, k) = copy_of[mesh.F(t, k)];
  append_copies(out, mesh, copy_of);
  for (size_t k = 0; k < out.copied_from.size(); ++k) out.lower_side.push_back(static_cast<int32_t>(nv + int64_t(k)));
  auto copied_from_or = [&](int32_t v) { return v >= nv ? out.copied_from[size_t(v - nv)] : v; };
  // The inner-lip landmarks go onto the cut, each on its own lip's side of it: the facing pair
  // 61/67 at the first middle waypoint (the original for the upper lip, the copy for the lower),
  // and so on. On a welded mouth the closest point to an upper inner-lip landmark can be a
  // lower-lip vertex (the ground-truth fixture's upper lip hangs over the slit); the mapping
  // takes a lip's side from where its inner landmarks lie along the surface.
  auto on_side = [&](int32_t v, bool as_vertex) {
    SurfacePoint s;
    if (as_vertex) {
      s.vertex = v;
      return s;
    }
    for (int32_t j = faces.offsets[copied_from_or(v)]; j < faces.offsets[copied_from_or(v) + 1]; ++j) {
      const int32_t t = faces.items[size_t(j)];
      for (int k = 0; k < 3; ++k)
        if (out.mesh.F(t, k) == v) {
          s.triangle = t;
          s.bary = Eigen::Vector3f::Zero();
          s.bary[k] = 1;
          return s;
        }
    }
    s.vertex = v;  // no triangle on that side (not reached: every cut vertex has two sides)
    return s;
  };
  const int facing[3][2] = {{61, 67}, {62, 66}, {63, 65}};
  for (int k = 0; k < 3; ++k) {
    const int32_t w = way[size_t(k) + 1];
    auto it = copy_of.find(w);
    if (it == copy_of.end()) continue;
    for (int side = 0; side < 2; ++side) {
      SurfacePoint& s = out.landmarks.points[size_t(facing[k][side])];
      s = on_side(side == 0 ? w : it->second, s.vertex >= 0);
    }
  }
  return out;
}
}  // namespace

}  // namespace facexfer::transfer
