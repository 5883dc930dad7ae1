// The contract between the mapping stage (host/mapping) and the transfer stage (host/transfer):
// for every target vertex, where it lives on the source surface (DESIGN §3).
// Owned by the mapping stage; fields may be added, not changed in meaning.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "host/mesh/mesh.h"

namespace facexfer {

struct Mapping {
  int64_t num_source_vertices = 0;
  int64_t num_target_vertices = 0;
  // Added by the mapping stage (host/mapping/mapping_io.h): the source's triangle count and
  // fingerprints of both meshes' triangle lists (topology_hash), so that a mapping file read
  // back can be checked against the meshes it is applied to.
  int64_t num_source_triangles = 0;
  uint64_t source_topology_hash = 0;
  uint64_t target_topology_hash = 0;

  // Per target vertex (#Vt entries / rows):
  std::vector<int32_t> region;           // super-triangle id in [0, #regions) (every vertex ends labelled)
  std::vector<int32_t> source_triangle;  // triangle id in the source mesh's F
  MatrixX3f bary;                        // #Vt x 3 barycentric coordinates of the foot point on it
  std::vector<float> offset;             // signed offset along the source triangle normal (source units)

  // Per region r: the linear map A_r taking a displacement in source mesh coordinates to target
  // mesh coordinates. By default the same for every region, the faces' displacement frame
  // (rotation and scale, build_mapping.h DisplacementMap::kSimilarity); with kAffine the
  // super-triangle's deformation term, canonical frames included.
  std::vector<Eigen::Matrix3f> region_maps;

  // Target vertices that are landmarks, and which of the 68 each is (they take their landmark's
  // displacement). Same length.
  std::vector<int32_t> landmark_target_vertex;
  std::vector<int32_t> landmark_index;

  // The source landmarks (on the source neutral) the mapping was built with.
  Landmarks source_landmarks;
};

}  // namespace facexfer
