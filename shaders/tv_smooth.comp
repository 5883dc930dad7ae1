// Gaussian-weighted TV smoothing of displacement fields, one Jacobi/IRLS iteration or the
// per-vertex energy terms (cpu_reference/tv_smooth.h has the energy, the iteration and why the
// energy falls). Fields packed side by side (ref::pack_fields), the host padding their count to
// a multiple of 4 with zero fields: element (vertex i, axis c, field s) at (3 i + c) * #S4 + s.
// One invocation per (vertex, 4 fields), g = i * #S4/4 + s4: each neighbour's index and weight
// is read once for 4 fields and its values as one vec4, a quarter of the loads of one field per
// lane (llvmpipe gathers every lane's load). Every expression is smoothed in one dispatch (2D
// only to stay within the group-count limit: g = (group.y * groups.x + group.x) * local size +
// local id). Double buffered: reads `din`, writes `dout`; no atomics. Per component the same
// float arithmetic, in the same order, as cpu_reference/tv_smooth.cpp.
//   MODE 0: dout = the next iterate (#V*3*#S4, packed).
//   MODE 1: dout[i*#S4 + s] = 1/2|d_i - d0_i|^2 + lambda_s sum_j w_ij phi(|d_i - d_j|) (#V*#S4).
#version 450

layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int MODE = 0;

layout(std430, set = 0, binding = 0) readonly buffer Offsets { int offsets[]; };   // #V+1
layout(std430, set = 0, binding = 1) readonly buffer Items { int items[]; };       // offsets[#V]
layout(std430, set = 0, binding = 2) readonly buffer Weights { float weights[]; }; // offsets[#V]
layout(std430, set = 0, binding = 3) readonly buffer Fixed { int fixed_flag[]; };  // #V, non-zero: fixed
layout(std430, set = 0, binding = 4) readonly buffer Params { vec4 params[]; };    // #S4/4 lambdas, then #S4/4 eps
layout(std430, set = 0, binding = 5) readonly buffer D0 { vec4 d0[]; };            // #V*3*#S4/4
layout(std430, set = 0, binding = 6) readonly buffer Din { vec4 din[]; };          // #V*3*#S4/4
layout(std430, set = 0, binding = 7) writeonly buffer Dout { vec4 dout[]; };

layout(push_constant) uniform Push {
  uint num_vertices;
  uint num_quads;  // #S4 / 4
} pc;

void main() {
  uint g = (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * gl_WorkGroupSize.x + gl_LocalInvocationID.x;
  uint nq = pc.num_quads;
  if (nq == 0u || g >= pc.num_vertices * nq) return;
  uint i = g / nq, s = g - i * nq;
  vec4 lambda = params[s], eps = params[nq + s];
  uint oi = 3u * i * nq + s;
  vec4 xi = din[oi], yi = din[oi + nq], zi = din[oi + 2u * nq];

  if (MODE == 0) {
    if (fixed_flag[i] != 0) {
      dout[oi] = d0[oi];
      dout[oi + nq] = d0[oi + nq];
      dout[oi + 2u * nq] = d0[oi + 2u * nq];
      return;
    }
    vec4 two_lambda = 2.0 * lambda;
    vec4 sc = vec4(0.0), ax = vec4(0.0), ay = vec4(0.0), az = vec4(0.0);
    for (int k = offsets[i]; k < offsets[i + 1u]; ++k) {
      uint oj = 3u * uint(items[k]) * nq + s;
      vec4 xj = din[oj], yj = din[oj + nq], zj = din[oj + 2u * nq];
      vec4 dx = xj - xi, dy = yj - yi, dz = zj - zi;
      vec4 r = sqrt(dx * dx + dy * dy + dz * dz);
      vec4 c = two_lambda * weights[k] / max(r, eps);
      sc += c;
      ax += c * xj;
      ay += c * yj;
      az += c * zj;
    }
    vec4 inv = 1.0 / (1.0 + sc);
    // A field with lambda 0 (a zero field, the padding) keeps its data exactly, as the
    // reference's early return does (bit for bit, the sign of a zero included).
    bvec4 keep = equal(two_lambda, vec4(0.0));
    dout[oi] = mix((d0[oi] + ax) * inv, d0[oi], keep);
    dout[oi + nq] = mix((d0[oi + nq] + ay) * inv, d0[oi + nq], keep);
    dout[oi + 2u * nq] = mix((d0[oi + 2u * nq] + az) * inv, d0[oi + 2u * nq], keep);
  } else {
    vec4 ex = xi - d0[oi], ey = yi - d0[oi + nq], ez = zi - d0[oi + 2u * nq];
    vec4 tv = vec4(0.0);
    for (int k = offsets[i]; k < offsets[i + 1u]; ++k) {
      uint oj = 3u * uint(items[k]) * nq + s;
      vec4 dx = din[oj] - xi, dy = din[oj + nq] - yi, dz = din[oj + 2u * nq] - zi;
      vec4 r = sqrt(dx * dx + dy * dy + dz * dz);
      vec4 phi = mix(r * r / (2.0 * eps) + 0.5 * eps, r, greaterThanEqual(r, eps));
      tv += weights[k] * phi;
    }
    dout[g] = 0.5 * (ex * ex + ey * ey + ez * ez) + lambda * tv;
  }
}
