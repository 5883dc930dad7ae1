// Gaussian-weighted TV smoothing of displacement fields, one Jacobi/IRLS iteration or the
// per-vertex energy terms (cpu_reference/tv_smooth.h has the energy, the iteration and why the
// energy falls). A 2D dispatch: x over vertices, y over fields, so every expression is smoothed
// in one dispatch. Double buffered: reads `din`, writes `dout`; no atomics. Same float
// arithmetic order as cpu_reference/tv_smooth.cpp.
//   MODE 0: dout[s][i] = the next iterate (#S*#V*3).
//   MODE 1: dout[s*#V + i] = 1/2|d_i - d0_i|^2 + lambda_s sum_j w_ij phi(|d_i - d_j|) (#S*#V).
#version 450

layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int MODE = 0;

layout(std430, set = 0, binding = 0) readonly buffer Offsets { int offsets[]; };   // #V+1
layout(std430, set = 0, binding = 1) readonly buffer Items { int items[]; };       // offsets[#V]
layout(std430, set = 0, binding = 2) readonly buffer Weights { float weights[]; }; // offsets[#V]
layout(std430, set = 0, binding = 3) readonly buffer Fixed { int fixed_flag[]; };  // #V, non-zero: fixed
layout(std430, set = 0, binding = 4) readonly buffer Params { float params[]; };   // #S*2: lambda_s, eps_s
layout(std430, set = 0, binding = 5) readonly buffer D0 { float d0[]; };           // #S*#V*3
layout(std430, set = 0, binding = 6) readonly buffer Din { float din[]; };         // #S*#V*3
layout(std430, set = 0, binding = 7) writeonly buffer Dout { float dout[]; };

layout(push_constant) uniform Push {
  uint num_vertices;
  uint num_fields;
} pc;

void main() {
  uint i = gl_GlobalInvocationID.x;
  uint s = gl_WorkGroupID.y;
  if (i >= pc.num_vertices || s >= pc.num_fields) return;
  uint base = s * pc.num_vertices * 3u;
  float lambda = params[2u * s], eps = params[2u * s + 1u];
  uint oi = base + 3u * i;
  float xi = din[oi], yi = din[oi + 1u], zi = din[oi + 2u];

  if (MODE == 0) {
    float two_lambda = 2.0 * lambda;
    if (fixed_flag[i] != 0 || two_lambda == 0.0) {
      dout[oi] = d0[oi];
      dout[oi + 1u] = d0[oi + 1u];
      dout[oi + 2u] = d0[oi + 2u];
      return;
    }
    float sc = 0.0, ax = 0.0, ay = 0.0, az = 0.0;
    for (int k = offsets[i]; k < offsets[i + 1u]; ++k) {
      uint oj = base + 3u * uint(items[k]);
      float xj = din[oj], yj = din[oj + 1u], zj = din[oj + 2u];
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
    dout[oi + 1u] = (d0[oi + 1u] + ay) * inv;
    dout[oi + 2u] = (d0[oi + 2u] + az) * inv;
  } else {
    float ex = xi - d0[oi], ey = yi - d0[oi + 1u], ez = zi - d0[oi + 2u];
    float tv = 0.0;
    for (int k = offsets[i]; k < offsets[i + 1u]; ++k) {
      uint oj = base + 3u * uint(items[k]);
      float dx = din[oj] - xi, dy = din[oj + 1u] - yi, dz = din[oj + 2u] - zi;
      float r = sqrt(dx * dx + dy * dy + dz * dz);
      float phi = r >= eps ? r : r * r / (2.0 * eps) + 0.5 * eps;
      tv += weights[k] * phi;
    }
    dout[s * pc.num_vertices + i] = 0.5 * (ex * ex + ey * ey + ez * ez) + lambda * tv;
  }
}
