// classify: the super-triangle containing each point's XY projection (paper Eq. 2) and its
// barycentric coordinates. The specification, tie rule included, is cpu_reference/classify.h;
// this shader performs the same float operations in the same order, `precise` so that no
// multiply-add is fused, hence identical labels.
#version 450

layout(local_size_x_id = 0) in;

layout(std430, set = 0, binding = 0) readonly buffer Points { float points[]; };      // #N*3
layout(std430, set = 0, binding = 1) readonly buffer Corners { float corners[]; };    // #L*2
layout(std430, set = 0, binding = 2) readonly buffer Triangles { int triangles[]; };  // #T*3
layout(std430, set = 0, binding = 3) writeonly buffer Labels { int labels[]; };       // #N
layout(std430, set = 0, binding = 4) writeonly buffer Bary { float bary[]; };         // #N*3

layout(push_constant) uniform Push {
  uint num_points;
  uint num_triangles;
  float min_z;
} pc;

float edge_function(int i, int j, float px, float py) {
  int lo = min(i, j), hi = max(i, j);
  float ax = corners[2 * lo], ay = corners[2 * lo + 1];
  precise float ex = corners[2 * hi] - ax;
  precise float ey = corners[2 * hi + 1] - ay;
  precise float dy = py - ay;
  precise float dx = px - ax;
  precise float e1 = ex * dy;
  precise float e2 = ey * dx;
  precise float e = e1 - e2;
  return i < j ? e : -e;
}

void main() {
  uint p = gl_GlobalInvocationID.x;
  if (p >= pc.num_points) return;
  float px = points[3 * p], py = points[3 * p + 1];
  int label = -1;
  vec3 b = vec3(0.0);
  uint num_triangles = points[3 * p + 2] >= pc.min_z ? pc.num_triangles : 0u;
  for (uint t = 0; t < num_triangles; ++t) {
    int ia = triangles[3 * t], ib = triangles[3 * t + 1], ic = triangles[3 * t + 2];
    float area = edge_function(ia, ib, corners[2 * ic], corners[2 * ic + 1]);
    float s = area > 0.0 ? 1.0 : (area < 0.0 ? -1.0 : 0.0);
    if (s == 0.0) continue;
    float e_bc = edge_function(ib, ic, px, py);
    float e_ca = edge_function(ic, ia, px, py);
    float e_ab = edge_function(ia, ib, px, py);
    if (s * e_bc >= 0.0 && s * e_ca >= 0.0 && s * e_ab >= 0.0) {
      label = int(t);
      precise float sum = e_bc + e_ca + e_ab;
      b = vec3(e_bc / sum, e_ca / sum, e_ab / sum);
      break;
    }
  }
  labels[p] = label;
  bary[3 * p] = b.x;
  bary[3 * p + 1] = b.y;
  bary[3 * p + 2] = b.z;
}
