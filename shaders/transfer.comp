// Displacement transfer (DESIGN §4): for target vertex p and expression s,
//   d_s[p] = A_{region[p]} * (w0 * delta_s[c0] + w1 * delta_s[c1] + w2 * delta_s[c2]).
// A 2D dispatch: x over target vertices, y over the expressions of this batch, so every
// expression goes in one dispatch. Each invocation writes its own output: no atomics.
// Same arithmetic order as cpu_reference/transfer.cpp.
#version 450

layout(local_size_x_id = 0) in;

layout(std430, set = 0, binding = 0) readonly buffer Corners { int corners[]; };    // #Vt*3 source vertex ids
layout(std430, set = 0, binding = 1) readonly buffer Weights { float weights[]; };  // #Vt*3
layout(std430, set = 0, binding = 2) readonly buffer Region { int region[]; };      // #Vt
layout(std430, set = 0, binding = 3) readonly buffer Maps { float maps[]; };        // #R*9, row-major A_r
layout(std430, set = 0, binding = 4) readonly buffer Deltas { float deltas[]; };    // #S*#Vs*3
layout(std430, set = 0, binding = 5) writeonly buffer Out { float outd[]; };        // #S*#Vt*3

layout(push_constant) uniform Push {
  uint num_target;
  uint num_source;
  uint num_shapes;
} pc;

void main() {
  uint p = gl_GlobalInvocationID.x;
  uint s = gl_WorkGroupID.y;
  if (p >= pc.num_target || s >= pc.num_shapes) return;
  uint base = s * pc.num_source * 3u;
  int c0 = corners[3 * p], c1 = corners[3 * p + 1], c2 = corners[3 * p + 2];
  float w0 = weights[3 * p], w1 = weights[3 * p + 1], w2 = weights[3 * p + 2];
  float v[3];
  for (int c = 0; c < 3; ++c) {
    float acc = w0 * deltas[base + 3u * uint(c0) + uint(c)];
    acc += w1 * deltas[base + 3u * uint(c1) + uint(c)];
    acc += w2 * deltas[base + 3u * uint(c2) + uint(c)];
    v[c] = acc;
  }
  uint m = 9u * uint(region[p]);
  uint o = (s * pc.num_target + p) * 3u;
  for (int r = 0; r < 3; ++r) {
    float acc = maps[m + 3 * r] * v[0];
    acc += maps[m + 3 * r + 1] * v[1];
    acc += maps[m + 3 * r + 2] * v[2];
    outd[o + uint(r)] = acc;
  }
}
