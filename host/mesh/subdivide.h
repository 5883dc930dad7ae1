// Midpoint subdivision (each triangle into four, no smoothing), used to scale real meshes up to
// the sizes the benchmarks need (ICT FaceKit: 26.7k -> 105k -> 417k -> 1.66M vertices).
#pragma once

#include <vector>

#include "host/mesh/mesh.h"

namespace facexfer {

// Returns the subdivided mesh: the original vertices keep their indices [0, #V), then one new
// vertex per undirected edge at its midpoint. Triangle t becomes triangles 4t..4t+3. UVs and
// colours are interpolated likewise; polygons become triangles (face_polygon = identity).
// `rig_deltas`, if given, are per-vertex fields (#V x 3 each) subdivided in place the same way,
// so a rig's blendshapes follow the mesh. Landmarks given as vertices stay valid.
Mesh subdivide_midpoint(const Mesh& mesh, std::vector<MatrixX3f>* per_vertex_fields = nullptr);

// A rig subdivided `levels` times (neutral, blendshapes and landmarks).
Rig subdivide_rig(const Rig& rig, int levels);

}  // namespace facexfer
