// Gaussian-weighted TV smoothing of displacement fields, one Jacobi/IRLS iteration or the
// per-vertex energy terms (cpu_reference/tv_smooth.h has the energy, the iteration and why the
// energy falls). Fields packed side by side (ref::pack_fields): element (vertex i, axis c, field
// s) at (3 i + c) * #S + s. Each invocation takes LANES consecutive fields of one vertex:
//  - LANES 4 (4 or more fields; the host pads their count to a multiple of 4 with zero fields):
//    one vec4 load per neighbour value, and each neighbour's index and weight read once for 4
//    fields, a quarter of the loads of one field per lane (llvmpipe gathers every lane's load);
//  - LANES 1 (1 to 3 fields): the same code on one float, the other 3 components constants
//    (zero data, lambda 0, eps 1) that the compiler folds away.
// The buffers are declared as both float and vec4 arrays on the same bindings; a pipeline uses
// one view. g = i * #G + s (#G = #S / LANES groups), one invocation each; 2D only to stay within
// the group-count limit: g = (group.y * groups.x + group.x) * local size + local id. Every
// expression is smoothed in one dispatch. Double buffered: reads `din`, writes `dout`; no
// atomics. Per component the same float arithmetic, in the same order, as
// cpu_reference/tv_smooth.cpp.
//   MODE 0: dout = the next iterate (#V*3*#S, packed).
//   MODE 1: dout[i*#S + s] = 1/2|d_i - d0_i|^2 + lambda_s sum_j w_ij phi(|d_i - d_j|) (#V*#S).
#version 450

layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int MODE = 0;
layout(constant_id = 2) const int LANES = 4;  // 4 or 1

layout(std430, set = 0, binding = 0) readonly buffer Offsets { int offsets[]; };   // #V+1
layout(std430, set = 0, binding = 1) readonly buffer Items { int items[]; };       // offsets[#V]
layout(std430, set = 0, binding = 2) readonly buffer Weights { float weights[]; }; // offsets[#V]
layout(std430, set = 0, binding = 3) readonly buffer Fixed { int fixed_flag[]; };  // #V, non-zero: fixed
// #S lambdas, then #S eps.
layout(std430, set = 0, binding = 4) readonly buffer Params4 { vec4 params4[]; };
layout(std430, set = 0, binding = 4) readonly buffer Params1 { float params1[]; };
layout(std430, set = 0, binding = 5) readonly buffer D04 { vec4 d04[]; };          // #V*3*#S
layout(std430, set = 0, binding = 5) readonly buffer D01 { float d01[]; };
layout(std430, set = 0, binding = 6) readonly buffer Din4 { vec4 din4[]; };        // #V*3*#S
layout(std430, set = 0, binding = 6) readonly buffer Din1 { float din1[]; };
layout(std430, set = 0, binding = 7) writeonly buffer Dout4 { vec4 dout4[]; };
layout(std430, set = 0, binding = 7) writeonly buffer Dout1 { float dout1[]; };

layout(push_constant) uniform Push {
  uint num_vertices;
  uint num_groups;  // #G = #S / LANES
} pc;

vec4 d0(uint o) { return LANES == 4 ? d04[o] : vec4(d01[o], 0.0, 0.0, 0.0); }
vec4 din(uint o) { return LANES == 4 ? din4[o] : vec4(din1[o], 0.0, 0.0, 0.0); }
void store(uint o, vec4 v) {
  if (LANES == 4)
    dout4[o] = v;
  else
    dout1[o] = v.x;
}

void main() {
  uint g = (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * gl_WorkGroupSize.x + gl_LocalInvocationID.x;
  uint ng = pc.num_groups;
  if (ng == 0u || g >= pc.num_vertices * ng) return;
  uint i = g / ng, s = g - i * ng;
  // The unused components of LANES 1 hold a zero field's parameters: lambda 0, eps 1.
  vec4 lambda = LANES == 4 ? params4[s] : vec4(params1[s], 0.0, 0.0, 0.0);
  vec4 eps = LANES == 4 ? params4[ng + s] : vec4(params1[ng + s], 1.0, 1.0, 1.0);
  uint oi = 3u * i * ng + s;
  vec4 xi = din(oi), yi = din(oi + ng), zi = din(oi + 2u * ng);

  if (MODE == 0) {
    if (fixed_flag[i] != 0) {
      store(oi, d0(oi));
      store(oi + ng, d0(oi + ng));
      store(oi + 2u * ng, d0(oi + 2u * ng));
      return;
    }
    vec4 two_lambda = 2.0 * lambda;
    vec4 sc = vec4(0.0), ax = vec4(0.0), ay = vec4(0.0), az = vec4(0.0);
    for (int k = offsets[i]; k < offsets[i + 1u]; ++k) {
      uint oj = 3u * uint(items[k]) * ng + s;
      vec4 xj = din(oj), yj = din(oj + ng), zj = din(oj + 2u * ng);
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
    store(oi, mix((d0(oi) + ax) * inv, d0(oi), keep));
    store(oi + ng, mix((d0(oi + ng) + ay) * inv, d0(oi + ng), keep));
    store(oi + 2u * ng, mix((d0(oi + 2u * ng) + az) * inv, d0(oi + 2u * ng), keep));
  } else {
    vec4 ex = xi - d0(oi), ey = yi - d0(oi + ng), ez = zi - d0(oi + 2u * ng);
    vec4 tv = vec4(0.0);
    for (int k = offsets[i]; k < offsets[i + 1u]; ++k) {
      uint oj = 3u * uint(items[k]) * ng + s;
      vec4 dx = din(oj) - xi, dy = din(oj + ng) - yi, dz = din(oj + 2u * ng) - zi;
      vec4 r = sqrt(dx * dx + dy * dy + dz * dz);
      vec4 phi = mix(r * r / (2.0 * eps) + 0.5 * eps, r, greaterThanEqual(r, eps));
      tv += weights[k] * phi;
    }
    store(g, 0.5 * (ex * ex + ey * ey + ez * ez) + lambda * tv);
  }
}
