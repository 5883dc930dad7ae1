#include "host/transfer/transfer_map.h"

#include "host/mapping/build_mapping.h"

#include <cmath>
#include <string>

namespace facexfer::transfer {

Status validate_mapping(const Mapping& m, const Mesh& source, const Mesh& target, const std::string& what) {
  auto n = [](auto v) { return std::to_string(v); };
  if (m.num_source_vertices != source.num_vertices())
    return error(what + " was made for a source of " + n(m.num_source_vertices) + " vertices; this source has " +
                 n(source.num_vertices()));
  if (m.num_target_vertices != target.num_vertices())
    return error(what + " was made for a target of " + n(m.num_target_vertices) + " vertices; this target has " +
                 n(target.num_vertices()));
  const size_t nt = static_cast<size_t>(target.num_vertices());
  if (m.region.size() != nt || m.source_triangle.size() != nt || static_cast<size_t>(m.bary.rows()) != nt)
    return error(what + ": per-vertex arrays (regions " + n(m.region.size()) + ", triangles " +
                 n(m.source_triangle.size()) + ", barycentrics " + n(m.bary.rows()) + ") do not match the target's " +
                 n(nt) + " vertices");
  if (m.region_maps.empty() && nt > 0) return error(what + " has no region maps");
  for (size_t p = 0; p < nt; ++p) {
    if (m.region[p] < 0 || m.region[p] >= static_cast<int32_t>(m.region_maps.size()))
      return error(what + ": target vertex " + n(p) + " has region " + n(m.region[p]) + " of " +
                   n(m.region_maps.size()));
    if (m.source_triangle[p] < 0 || m.source_triangle[p] >= source.num_faces())
      return error(what + ": target vertex " + n(p) + " maps to source triangle " + n(m.source_triangle[p]) +
                   ", the source has " + n(source.num_faces()));
    if (!m.bary.row(p).allFinite()) return error(what + ": target vertex " + n(p) + " has non-finite barycentrics");
  }
  for (const auto& A : m.region_maps)
    if (!A.allFinite()) return error(what + ": a region map is not finite");
  if (m.landmark_target_vertex.size() != m.landmark_index.size())
    return error(what + ": " + n(m.landmark_target_vertex.size()) + " landmark vertices but " +
                 n(m.landmark_index.size()) + " landmark indices");
  for (size_t k = 0; k < m.landmark_target_vertex.size(); ++k) {
    if (m.landmark_target_vertex[k] < 0 || m.landmark_target_vertex[k] >= static_cast<int32_t>(nt))
      return error(what + ": landmark vertex " + n(m.landmark_target_vertex[k]) + " outside the target");
    if (m.landmark_index[k] < 0 || m.landmark_index[k] >= kNumLandmarks)
      return error(what + ": landmark index " + n(m.landmark_index[k]) + " outside 0..67");
  }
  if (!m.source_landmarks.empty()) FX_RETURN_IF_ERROR(validate_landmarks(source, m.source_landmarks, what));
  return ok_status();
}

Weld seam_weld(const Mesh& target, const Mapping& mapping) {
  return weld_coincident(target, [&](int32_t a, int32_t b) {
    return mapping.source_triangle[size_t(a)] == mapping.source_triangle[size_t(b)] &&
           mapping.bary.row(a) == mapping.bary.row(b) && mapping.offset[size_t(a)] == mapping.offset[size_t(b)] &&
           mapping.region[size_t(a)] == mapping.region[size_t(b)];
  });
}

Mapping restrict_mapping(const Mapping& mapping, const Weld& weld) {
  Mapping m = facexfer::mapping::with_target_vertices(mapping, weld.first);
  for (int32_t& v : m.landmark_target_vertex) v = weld.to_welded[size_t(v)];
  return m;
}

Result<ref::TransferMap> pack_transfer_map(const Mapping& m, const Mesh& source, const Landmarks& source_landmarks) {
  ref::TransferMap t;
  const int64_t nt = m.num_target_vertices;
  t.num_source_vertices = source.num_vertices();
  t.corners.resize(nt, 3);
  t.weights = m.bary;
  t.region = m.region;
  for (int64_t p = 0; p < nt; ++p) t.corners.row(p) = source.F.row(m.source_triangle[p]);
  for (const auto& A : m.region_maps) t.maps.emplace_back(A);
  const Landmarks& lms = m.source_landmarks.empty() ? source_landmarks : m.source_landmarks;
  if (!m.landmark_target_vertex.empty() && lms.empty())
    return error("the mapping pins target landmarks but neither it nor the source rig has landmarks");
  for (size_t k = 0; k < m.landmark_target_vertex.size(); ++k) {
    const int32_t p = m.landmark_target_vertex[k];
    const SurfacePoint& sp = lms.points[m.landmark_index[k]];
    if (sp.vertex >= 0) {
      t.corners.row(p).setConstant(sp.vertex);
      t.weights.row(p) = Eigen::RowVector3f(1, 0, 0);
    } else {
      t.corners.row(p) = source.F.row(sp.triangle);
      t.weights.row(p) = sp.bary.transpose();
    }
  }
  return t;
}

}  // namespace facexfer::transfer
