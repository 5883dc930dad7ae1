#include "host/mesh/mesh.h"

#include "host/mesh/weld.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

namespace facexfer {

Eigen::Vector3f value_at(const MatrixX3f& X, const MatrixX3i& F, const SurfacePoint& p) {
  if (p.triangle < 0) return X.row(p.vertex).transpose();
  Eigen::Vector3f x = Eigen::Vector3f::Zero();
  for (int c = 0; c < 3; ++c) x += p.bary[c] * X.row(F(p.triangle, c)).transpose();
  return x;
}

Eigen::Vector3f landmark_position(const Mesh& mesh, const SurfacePoint& p) { return value_at(mesh.V, mesh.F, p); }

int32_t landmark_vertex(const Mesh& mesh, const SurfacePoint& p) {
  if (p.triangle < 0) return p.vertex;
  int k = 0;
  for (int j = 1; j < 3; ++j)
    if (p.bary[j] > p.bary[k]) k = j;
  return mesh.F(p.triangle, k);
}

MatrixX3f landmark_positions(const Mesh& mesh, const Landmarks& landmarks) {
  MatrixX3f P(static_cast<Eigen::Index>(landmarks.points.size()), 3);
  for (size_t i = 0; i < landmarks.points.size(); ++i)
    P.row(static_cast<Eigen::Index>(i)) = landmark_position(mesh, landmarks.points[i]).transpose();
  return P;
}

Status validate_mesh(const Mesh& mesh, const std::string& what) {
  const int64_t nv = mesh.num_vertices();
  if (nv == 0) return error(what + ": the mesh has no vertices");
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i)
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(mesh.V(i, c)))
        return error(what + ": vertex " + std::to_string(i) + " has a non-finite coordinate (" +
                     std::to_string(mesh.V(i, c)) + ")");
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t)
    for (int c = 0; c < 3; ++c)
      if (mesh.F(t, c) < 0 || mesh.F(t, c) >= nv)
        return error(what + ": triangle " + std::to_string(t) + " refers to vertex " +
                     std::to_string(mesh.F(t, c)) + ", out of range [0, " + std::to_string(nv) + ")");
  if (!mesh.face_polygon.empty() && static_cast<int64_t>(mesh.face_polygon.size()) != mesh.num_faces())
    return error(what + ": face_polygon has " + std::to_string(mesh.face_polygon.size()) +
                 " entries for " + std::to_string(mesh.num_faces()) + " triangles");
  if (mesh.FUV.rows() > 0) {
    if (mesh.FUV.rows() != mesh.F.rows()) return error(what + ": UV faces do not match the triangles");
    for (Eigen::Index t = 0; t < mesh.FUV.rows(); ++t)
      for (int c = 0; c < 3; ++c)
        if (mesh.FUV(t, c) < 0 || mesh.FUV(t, c) >= mesh.UV.rows())
          return error(what + ": triangle " + std::to_string(t) + " refers to texture coordinate " +
                       std::to_string(mesh.FUV(t, c)) + ", out of range [0, " +
                       std::to_string(mesh.UV.rows()) + ")");
    for (Eigen::Index i = 0; i < mesh.UV.rows(); ++i)
      if (!std::isfinite(mesh.UV(i, 0)) || !std::isfinite(mesh.UV(i, 1)))
        return error(what + ": texture coordinate " + std::to_string(i) + " is not finite");
  }
  if (mesh.C.rows() > 0 && mesh.C.rows() != mesh.V.rows())
    return error(what + ": " + std::to_string(mesh.C.rows()) + " vertex colours for " +
                 std::to_string(nv) + " vertices");
  for (const auto& g : mesh.groups)
    for (int32_t v : g.vertices)
      if (v < 0 || v >= nv) return error(what + ": group '" + g.name + "' refers to vertex " + std::to_string(v));
  if (!mesh.face_material.empty()) {
    if (static_cast<int64_t>(mesh.face_material.size()) != mesh.num_faces())
      return error(what + ": " + std::to_string(mesh.face_material.size()) + " triangle materials for " +
                   std::to_string(mesh.num_faces()) + " triangles");
    for (size_t t = 0; t < mesh.face_material.size(); ++t)
      if (mesh.face_material[t] < -1 || mesh.face_material[t] >= static_cast<int32_t>(mesh.materials.size()))
        return error(what + ": triangle " + std::to_string(t) + " has material " + std::to_string(mesh.face_material[t]) +
                     ", out of range [-1, " + std::to_string(mesh.materials.size()) + ")");
  }
  for (const Material& mat : mesh.materials)
    for (const TextureSlot* slot : mat.slots())
      if (slot->image < -1 || slot->image >= static_cast<int32_t>(mesh.images.size()))
        return error(what + ": material '" + mat.name + "' refers to image " + std::to_string(slot->image) +
                     ", out of range [0, " + std::to_string(mesh.images.size()) + ")");
  return ok_status();
}

Status validate_landmarks(const Mesh& mesh, const Landmarks& lm, const std::string& what) {
  if (lm.empty()) return ok_status();
  if (static_cast<int>(lm.points.size()) != kNumLandmarks)
    return error(what + ": " + std::to_string(lm.points.size()) + " landmarks, expected " +
                 std::to_string(kNumLandmarks));
  for (size_t i = 0; i < lm.points.size(); ++i) {
    const SurfacePoint& p = lm.points[i];
    if (p.triangle >= 0) {
      if (p.triangle >= mesh.num_faces())
        return error(what + ": landmark " + std::to_string(i) + " is on triangle " +
                     std::to_string(p.triangle) + ", out of range [0, " + std::to_string(mesh.num_faces()) + ")");
      if (!p.bary.allFinite()) return error(what + ": landmark " + std::to_string(i) + " has non-finite barycentrics");
    } else if (p.vertex < 0 || p.vertex >= mesh.num_vertices()) {
      return error(what + ": landmark " + std::to_string(i) + " is vertex " + std::to_string(p.vertex) +
                   ", out of range [0, " + std::to_string(mesh.num_vertices()) + ")");
    }
  }
  return ok_status();
}

Status validate_rig(const Rig& rig, const std::string& what) {
  FX_RETURN_IF_ERROR(validate_mesh(rig.neutral, what));
  if (rig.names.size() != rig.deltas.size())
    return error(what + ": " + std::to_string(rig.names.size()) + " names for " +
                 std::to_string(rig.deltas.size()) + " blendshapes");
  for (size_t k = 0; k < rig.deltas.size(); ++k) {
    if (rig.deltas[k].rows() != rig.neutral.V.rows())
      return error(what + ": expression '" + rig.names[k] + "' has " + std::to_string(rig.deltas[k].rows()) +
                   " vertices, the neutral has " + std::to_string(rig.neutral.V.rows()));
    if (!rig.deltas[k].allFinite()) return error(what + ": expression '" + rig.names[k] + "' has non-finite values");
  }
  return validate_landmarks(rig.neutral, rig.landmarks, what);
}

namespace {

int32_t find_root(std::vector<int32_t>& parent, int32_t x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// Union-find over vertices: join keeps the lowest vertex as the root.
void join(std::vector<int32_t>& parent, int32_t x, int32_t y) {
  const int32_t a = find_root(parent, x), b = find_root(parent, y);
  if (a != b) parent[std::max(a, b)] = std::min(a, b);
}

// The forest of the vertices joined along every triangle's edges.
std::vector<int32_t> triangle_forest(const Mesh& mesh) {
  std::vector<int32_t> parent(static_cast<size_t>(mesh.num_vertices()));
  std::iota(parent.begin(), parent.end(), 0);
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t)
    for (int c = 1; c < 3; ++c) join(parent, mesh.F(t, 0), mesh.F(t, c));
  return parent;
}

// Component ids 0.. numbered by each component's lowest vertex, and their count.
std::vector<int32_t> label_components(std::vector<int32_t>& parent, int32_t* count) {
  const auto nv = static_cast<int32_t>(parent.size());
  std::vector<int32_t> label(nv, -1), id_of_root(nv, -1);
  int32_t n = 0;
  for (int32_t v = 0; v < nv; ++v) {
    const int32_t r = find_root(parent, v);
    if (id_of_root[r] < 0) id_of_root[r] = n++;
    label[v] = id_of_root[r];
  }
  if (count) *count = n;
  return label;
}

}  // namespace

std::vector<int32_t> connected_components(const Mesh& mesh, int32_t* count) {
  std::vector<int32_t> parent = triangle_forest(mesh);
  return label_components(parent, count);
}

std::vector<int32_t> welded_components(const Mesh& mesh, double tolerance, int32_t* count) {
  std::vector<int32_t> parent = triangle_forest(mesh);
  const Csr runs = coincident_runs(mesh, tolerance);
  for (size_t r = 0; r + 1 < runs.offsets.size(); ++r)
    for (int32_t k = runs.offsets[r] + 1; k < runs.offsets[r + 1]; ++k)
      join(parent, runs.items[size_t(k)], runs.items[size_t(k - 1)]);
  return label_components(parent, count);
}

Bounds bounds(const MatrixX3f& V) {
  return {V.colwise().minCoeff().transpose(), V.colwise().maxCoeff().transpose()};
}

}  // namespace facexfer
