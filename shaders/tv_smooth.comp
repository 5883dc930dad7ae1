// Gaussian-weighted TV smoothing of displacement fields, one Jacobi/IRLS iteration or the
// per-vertex energy terms (cpu_reference/tv_smooth.h has the energy, the iteration and why the
// energy falls). Fields packed side by side (ref::pack_fields): element (vertex i, axis c,
// field s) at (3 i + c) * #S + s. One invocation per (vertex, field), g = i * #S + s, so the
// lanes of a workgroup are the fields of one or two vertices: they walk the same neighbour list
// and read neighbouring floats. Every expression is smoothed in one dispatch (2D only to stay
// within the group-count limit: g = (group.y * groups.x + group.x) * local size + local id).
// Double buffered: reads `din`, writes `dout`; no atomics. Same float arithmetic order as
// cpu_reference/tv_smooth.cpp.
//   MODE 0: dout = the next iterate (#V*3*#S, packed).
//   MODE 1: dout[i*#S + s] = 1/2|d_i - d0_i|^2 + lambda_s sum_j w_ij phi(|d_i - d_j|) (#V*#S).
#version 450

layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int MODE = 0;

layout(std430, set = 0, binding = 0) readonly buffer Offsets { int offsets[]; };   // #V+1
layout(std430, set = 0, binding = 1) readonly buffer Items { int items[]; };       // offsets[#V]
layout(std430, set = 0, binding = 2) readonly buffer Weights { float weights[]; }; // offsets[#V]
layout(std430, set = 0, binding = 3) readonly buffer Fixed { int fixed_flag[]; };  // #V, non-zero: fixed
layout(std430, set = 0, binding = 4) readonly buffer Params { float params[]; };   // #S*2: lambda_s, eps_s
layout(std430, set = 0, binding = 5) readonly buffer D0 { float d0[]; };           // #V*3*#S
layout(std430, set = 0, binding = 6) readonly buffer Din { float din[]; };         // #V*3*#S
layout(std430, set = 0, binding = 7) writeonly buffer Dout { float dout[]; };

layout(push_constant) uniform Push {
  uint num_vertices;
  uint num_fields;
} pc;

void main() {
  uint g = (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * gl_WorkGroupSize.x + gl_LocalInvocationID.x;
  uint ns = pc.num_fields;
  if (ns == 0u || g >= pc.num_vertices * ns) return;
  uint i = g / ns, s = g - i * ns;
  float lambda = params[2u * s], eps = params[2u * s + 1u];
  uint oi = 3u * i * ns + s;
  float xi = din[oi], yi = din[oi + ns], zi = din[oi + 2u * ns];

  if (MODE == 0) {
    float two_lambda = 2.0 * lambda;
    if (fixed_flag[i] != 0 || two_lambda == 0.0) {
      dout[oi] = d0[oi];
      dout[oi + ns] = d0[oi + ns];
      dout[oi + 2u * ns] = d0[oi + 2u * ns];
      return;
    }
    float sc = 0.0, ax = 0.0, ay = 0.0, az = 0.0;
    for (int k = offsets[i]; k < offsets[i + 1u]; ++k) {
      uint oj = 3u * uint(items[k]) * ns + s;
      float xj = din[oj], yj = din[oj + ns], zj = din[oj + 2u * ns];
      float dx = xj - xi, dy = yj - yi, dz = zj - zi;
      float r = sqrt(dx * dx + dy * dy + dz * dz);
      float c = two_lambda * weights[k] / max(r, eps);
      sc += c;
      ax += c * xj;
      ay += c * yj;
      az += c * zj;
    }
    float inv = 1.0 / (1.0 + sc);
    dout[oi] = (d0[oi] + ax) * inv;
    dout[oi + ns] = (d0[oi + ns] + ay) * inv;
    dout[oi + 2u * ns] = (d0[oi + 2u * ns] + az) * inv;
  } else {
    float ex = xi - d0[oi], ey = yi - d0[oi + ns], ez = zi - d0[oi + 2u * ns];
    float tv = 0.0;
    for (int k = offsets[i]; k < offsets[i + 1u]; ++k) {
      uint oj = 3u * uint(items[k]) * ns + s;
      float dx = din[oj] - xi, dy = din[oj + ns] - yi, dz = din[oj + 2u * ns] - zi;
      float r = sqrt(dx * dx + dy * dy + dz * dz);
      float phi = r >= eps ? r : r * r / (2.0 * eps) + 0.5 * eps;
      tv += weights[k] * phi;
    }
    dout[g] = 0.5 * (ex * ex + ey * ey + ez * ez) + lambda * tv;
  }
}
