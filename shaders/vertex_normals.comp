// Area-weighted vertex normals: n_v = normalize(sum over incident triangles t of
// cross(b - a, c - a)), the cross product's length being twice t's area. A gather per vertex
// over a CSR incidence list (no float atomics, which lavapipe lacks), summed in increasing
// triangle id like cpu_reference/vertex_normals.cpp. A vertex with no area gets (0, 0, 0).
#version 450

layout(local_size_x_id = 0) in;

layout(std430, set = 0, binding = 0) readonly buffer Positions { float positions[]; };   // #V*3
layout(std430, set = 0, binding = 1) readonly buffer Triangles { int triangles[]; };     // #F*3
layout(std430, set = 0, binding = 2) readonly buffer Offsets { int offsets[]; };         // #V+1
layout(std430, set = 0, binding = 3) readonly buffer Incident { int incident[]; };       // offsets[#V]
layout(std430, set = 0, binding = 4) writeonly buffer Normals { float normals[]; };      // #V*3

layout(push_constant) uniform Push { uint num_vertices; } pc;

vec3 position(int v) { return vec3(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]); }

void main() {
  uint v = gl_GlobalInvocationID.x;
  if (v >= pc.num_vertices) return;
  vec3 n = vec3(0.0);
  for (int k = offsets[v]; k < offsets[v + 1]; ++k) {
    int t = incident[k];
    vec3 a = position(triangles[3 * t]);
    vec3 b = position(triangles[3 * t + 1]);
    vec3 c = position(triangles[3 * t + 2]);
    n += cross(b - a, c - a);
  }
  float len = length(n);
  n = len > 0.0 ? n / len : vec3(0.0);
  normals[3 * v] = n.x;
  normals[3 * v + 1] = n.y;
  normals[3 * v + 2] = n.z;
}
