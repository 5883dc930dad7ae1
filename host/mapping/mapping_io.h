// The mapping file: a Mapping (host/mapping/mapping.h) written once by `facexfer map` and read by
// every transfer that reuses it.
//
// Format (binary, little-endian, version 1):
//   bytes 0-7   magic: the 8 bytes {'F','X','M','A','P','\n',0x1a,0}
//   uint32      version (1)
//   uint32      number of regions R
//   int64       num_source_vertices, num_source_triangles, num_target_vertices (N)
//   uint64      source_topology_hash, target_topology_hash (topology_hash below)
//   uint32      number of landmark target vertices L, number of source landmarks S (0 or 68)
//   int32[N]    region            int32[N]   source_triangle
//   float[N*3]  bary (row-major)  float[N]   offset
//   float[R*9]  region_maps, each 3 x 3 row-major
//   int32[L]    landmark_target_vertex        int32[L] landmark_index
//   S x {int32 vertex, int32 triangle, float bary[3]}   source_landmarks
//   uint64      FNV-1a hash of all the bytes before it (detects a truncated or damaged file)
#pragma once

#include <filesystem>

#include "host/core/status.h"
#include "host/mapping/mapping.h"

namespace facexfer::mapping {

constexpr uint32_t kMappingFileVersion = 1;

// FNV-1a 64 of the vertex count and the triangle list (#F x 3 int32): equal for meshes of the
// same topology whatever their positions.
uint64_t topology_hash(const Mesh& mesh);

// Atomic (temporary file, then rename). Precondition: the vectors' sizes are consistent
// (checked: an inconsistent mapping is an error, nothing is written).
Status write_mapping(const Mapping& mapping, const std::filesystem::path& path);
// Errors name the file: wrong magic or version, truncated, checksum mismatch, indices out of range.
Result<Mapping> read_mapping(const std::filesystem::path& path);

// Checks that `mapping` was built for these meshes (vertex and triangle counts and topology
// hashes); the message says which one differs.
Status check_mapping_matches(const Mapping& mapping, const Mesh& source, const Mesh& target);

}  // namespace facexfer::mapping
