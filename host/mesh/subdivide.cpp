#include "host/mesh/subdivide.h"

#include <unordered_map>

namespace facexfer {

namespace {
uint64_t edge_key(int32_t a, int32_t b) {
  if (a > b) std::swap(a, b);
  return (uint64_t(uint32_t(a)) << 32) | uint32_t(b);
}

// Midpoints of every undirected edge of F, numbered from `first` in order of first appearance.
// Returns per triangle the three midpoint ids of edges (c, c+1).
MatrixX3i midpoints(const MatrixX3i& F, int32_t first, std::vector<std::pair<int32_t, int32_t>>* edges) {
  std::unordered_map<uint64_t, int32_t> id;
  id.reserve(F.rows() * 2);
  MatrixX3i M(F.rows(), 3);
  for (Eigen::Index t = 0; t < F.rows(); ++t)
    for (int c = 0; c < 3; ++c) {
      int32_t a = F(t, c), b = F(t, (c + 1) % 3);
      auto [it, inserted] = id.emplace(edge_key(a, b), first + static_cast<int32_t>(edges->size()));
      if (inserted) edges->emplace_back(a, b);
      M(t, c) = it->second;
    }
  return M;
}

template <typename Matrix>
Matrix extend(const Matrix& X, const std::vector<std::pair<int32_t, int32_t>>& edges) {
  Matrix Y(X.rows() + static_cast<Eigen::Index>(edges.size()), X.cols());
  Y.topRows(X.rows()) = X;
  for (size_t e = 0; e < edges.size(); ++e)
    Y.row(X.rows() + static_cast<Eigen::Index>(e)) = 0.5f * (X.row(edges[e].first) + X.row(edges[e].second));
  return Y;
}

// (a, b, c) with midpoints (ab, bc, ca) -> four counter-clockwise triangles.
MatrixX3i split(const MatrixX3i& F, const MatrixX3i& M) {
  MatrixX3i G(F.rows() * 4, 3);
  for (Eigen::Index t = 0; t < F.rows(); ++t) {
    const int32_t a = F(t, 0), b = F(t, 1), c = F(t, 2), ab = M(t, 0), bc = M(t, 1), ca = M(t, 2);
    G.row(4 * t) << a, ab, ca;
    G.row(4 * t + 1) << ab, b, bc;
    G.row(4 * t + 2) << ca, bc, c;
    G.row(4 * t + 3) << ab, bc, ca;
  }
  return G;
}
}  // namespace

Mesh subdivide_midpoint(const Mesh& mesh, std::vector<MatrixX3f>* fields) {
  std::vector<std::pair<int32_t, int32_t>> edges;
  const MatrixX3i M = midpoints(mesh.F, static_cast<int32_t>(mesh.num_vertices()), &edges);
  Mesh out;
  out.V = extend(mesh.V, edges);
  out.F = split(mesh.F, M);
  if (mesh.has_colors()) out.C = extend(mesh.C, edges);
  if (mesh.has_uv()) {
    std::vector<std::pair<int32_t, int32_t>> uv_edges;
    const MatrixX3i MU = midpoints(mesh.FUV, static_cast<int32_t>(mesh.UV.rows()), &uv_edges);
    out.UV = extend(mesh.UV, uv_edges);
    out.FUV = split(mesh.FUV, MU);
  }
  out.face_polygon.resize(out.F.rows());
  for (size_t t = 0; t < out.face_polygon.size(); ++t) out.face_polygon[t] = static_cast<int32_t>(t);
  out.polygon_sizes.assign(out.F.rows(), 3);
  out.groups = mesh.groups;  // original vertices keep their ids; new ones join no group
  out.materials = mesh.materials;
  out.images = mesh.images;
  if (!mesh.face_material.empty()) {  // triangle t's four children keep its material
    out.face_material.resize(mesh.face_material.size() * 4);
    for (size_t t = 0; t < out.face_material.size(); ++t) out.face_material[t] = mesh.face_material[t / 4];
  }
  if (fields)
    for (auto& f : *fields) f = extend(f, edges);
  return out;
}

Rig subdivide_rig(const Rig& rig, int levels) {
  Rig out = rig;
  for (int l = 0; l < levels; ++l) {
    // Landmarks on triangles refer to the old triangles: move them to the vertex-free form by
    // keeping vertex landmarks (indices survive) and re-expressing surface points on child 0..3.
    Mesh next = subdivide_midpoint(out.neutral, &out.deltas);
    // Vertex landmarks keep their index. A surface point (u, v, w) on (a, b, c) moves to the
    // child triangle that contains it, with coordinates re-expressed on the child's corners.
    for (auto& p : out.landmarks.points) {
      if (p.triangle < 0) continue;
      const Eigen::Vector3f b = p.bary;
      int child;
      Eigen::Vector3f nb;
      if (b[0] >= 0.5f) child = 0, nb = {2 * b[0] - 1, 2 * b[1], 2 * b[2]};       // (a, ab, ca)
      else if (b[1] >= 0.5f) child = 1, nb = {2 * b[0], 2 * b[1] - 1, 2 * b[2]};  // (ab, b, bc)
      else if (b[2] >= 0.5f) child = 2, nb = {2 * b[0], 2 * b[1], 2 * b[2] - 1};  // (ca, bc, c)
      else child = 3, nb = {1 - 2 * b[2], 1 - 2 * b[0], 1 - 2 * b[1]};            // (ab, bc, ca)
      p.triangle = 4 * p.triangle + child;
      p.bary = nb;
    }
    out.neutral = std::move(next);
  }
  return out;
}

}  // namespace facexfer
