// Mappings with exact expected answers, for testing the transfer stage on its own (without the
// mapping stage): a mesh onto itself, and a mesh onto a linearly transformed copy of itself.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "host/mapping/mapping.h"
#include "host/mesh/adjacency.h"
#include "host/mesh/mesh.h"

namespace facexfer::testing {

// Every target vertex v -> the first triangle incident to v, with the barycentrics of corner v
// (1 at v, 0 elsewhere); region[v] = v % num_regions, all maps = A. Landmark vertices of
// `landmarks` (vertex landmarks only) are pinned. A transfer through it returns A * delta.
inline Mapping copy_mapping(const Mesh& mesh, const Landmarks& landmarks, const Eigen::Matrix3f& A,
                            int num_regions = 1) {
  Mapping m;
  m.num_source_vertices = m.num_target_vertices = mesh.num_vertices();
  const Csr inc = vertex_faces(mesh.F, mesh.num_vertices());
  m.bary.setZero(mesh.num_vertices(), 3);
  for (int64_t v = 0; v < mesh.num_vertices(); ++v) {
    m.region.push_back(static_cast<int32_t>(v % num_regions));
    if (inc.size(static_cast<int32_t>(v)) == 0) {  // isolated vertex: any triangle, weight on corner 0
      m.source_triangle.push_back(0);
      m.bary(v, 0) = 1;
      continue;
    }
    const int32_t t = inc.items[inc.offsets[v]];
    m.source_triangle.push_back(t);
    for (int k = 0; k < 3; ++k)
      if (mesh.F(t, k) == v) {
        m.bary(v, k) = 1;
        break;
      }
  }
  m.offset.assign(mesh.num_vertices(), 0.0f);
  m.region_maps.assign(num_regions, A);
  for (int i = 0; i < static_cast<int>(landmarks.points.size()); ++i)
    if (landmarks.points[i].vertex >= 0) {
      m.landmark_target_vertex.push_back(landmarks.points[i].vertex);
      m.landmark_index.push_back(i);
    }
  m.source_landmarks = landmarks;
  return m;
}

// Target vertex v on source vertex to[v]: the first triangle incident to to[v], with the
// barycentrics of that corner (1 there, 0 elsewhere); one region, no maps, no landmarks.
inline Mapping vertex_mapping(const Mesh& source, const std::vector<int32_t>& to) {
  const Csr inc = vertex_faces(source.F, source.num_vertices());
  Mapping m;
  const auto n = static_cast<Eigen::Index>(to.size());
  m.num_source_vertices = source.num_vertices();
  m.num_source_triangles = source.num_faces();
  m.num_target_vertices = n;
  m.region.assign(to.size(), 0);
  m.source_triangle.resize(to.size());
  m.bary.setZero(n, 3);
  m.offset.assign(to.size(), 0.0f);
  for (Eigen::Index v = 0; v < n; ++v) {
    const int32_t t = inc.items[inc.offsets[to[size_t(v)]]];
    m.source_triangle[size_t(v)] = t;
    for (int k = 0; k < 3; ++k) m.bary(v, k) = source.F(t, k) == to[size_t(v)] ? 1.0f : 0.0f;
  }
  return m;
}

// A rotation about a tilted axis times a uniform scale: the "transformed copy" of the tests.
inline Eigen::Matrix3f rotation_scale(float degrees, float scale) {
  const Eigen::Vector3f axis = Eigen::Vector3f(0.3f, 1.0f, -0.2f).normalized();
  return scale * Eigen::AngleAxisf(degrees * 3.14159265f / 180.0f, axis).toRotationMatrix();
}

}  // namespace facexfer::testing
