// project: carry each target point into the source through its region's affine map, then the
// exact closest point (Ericson) on its candidate source triangles. The specification (normal
// agreement, tie rule) is cpu_reference/project.h; this shader performs the same float
// operations in the same order, `precise` so that nothing is fused. Decisions that depend only on
// products and sums (the Voronoi region of the closest point, normal agreement) therefore agree
// exactly with the CPU; divisions may round differently, which the tie tolerance absorbs.
#version 450

layout(local_size_x_id = 0) in;

layout(std430, set = 0, binding = 0) readonly buffer Points { float points[]; };        // #N*3
layout(std430, set = 0, binding = 1) readonly buffer Normals { float normals[]; };      // #N*3
layout(std430, set = 0, binding = 2) readonly buffer Lists { int lists[]; };            // #N*3: list, near, far
layout(std430, set = 0, binding = 3) readonly buffer Maps { float maps[]; };            // #R*24
layout(std430, set = 0, binding = 4) readonly buffer ListOffsets { int list_offsets[]; };  // #lists+1
layout(std430, set = 0, binding = 5) readonly buffer ListItems { int list_items[]; };
layout(std430, set = 0, binding = 6) readonly buffer SourceV { float source_v[]; };     // #Vs*3
layout(std430, set = 0, binding = 7) readonly buffer SourceF { int source_f[]; };       // #Fs*3
layout(std430, set = 0, binding = 8) readonly buffer SourceN { float source_n[]; };     // #Fs*3
layout(std430, set = 0, binding = 9) writeonly buffer OutTriangle { int out_triangle[]; };  // #N
layout(std430, set = 0, binding = 10) writeonly buffer OutFloats { float out_floats[]; };   // #N*5
layout(std430, set = 0, binding = 11) readonly buffer Blend { float blend[]; };         // #N
// ref::ProjectChunks: chunk_base then group_base (#lists+1 each); chunk boxes then group boxes.
layout(std430, set = 0, binding = 12) readonly buffer ChunkBase { int chunk_base[]; };  // 2*(#lists+1)
layout(std430, set = 0, binding = 13) readonly buffer ChunkBoxes { float chunk_boxes[]; };  // (#chunks+#groups)*6

layout(push_constant) uniform Push {
  uint num_points;
  float cos2;
  float tie_tolerance;
  float detour_factor2;
  float detour_add2;
  uint num_lists;   // group_base starts at chunk_base[num_lists + 1]
  uint num_chunks;  // group boxes start at chunk_boxes[6 * num_chunks]
} pc;

// Larger than any squared distance of finite points in float (1e38 < FLT_MAX).
const float kInf = 1e38;
// ref::kProjectChunk: candidates are scanned in chunks of this many list entries.
const int kChunk = 8;
// ref::kProjectGroup: chunks per group.
const int kGroup = 8;

float dot3(vec3 a, vec3 b) {
  precise float xy = a.x * b.x + a.y * b.y;
  precise float r = xy + a.z * b.z;
  return r;
}

vec3 vertex(int v) { return vec3(source_v[3 * v], source_v[3 * v + 1], source_v[3 * v + 2]); }

// Ericson, Real-Time Collision Detection §5.1.5; bary: weights of a, b, c.
vec3 closest_point(vec3 p, vec3 a, vec3 b, vec3 c, out vec3 bary) {
  precise vec3 ab = b - a;
  precise vec3 ac = c - a;
  precise vec3 ap = p - a;
  float d1 = dot3(ab, ap), d2 = dot3(ac, ap);
  if (d1 <= 0.0 && d2 <= 0.0) {
    bary = vec3(1, 0, 0);
    return a;
  }
  precise vec3 bp = p - b;
  float d3 = dot3(ab, bp), d4 = dot3(ac, bp);
  if (d3 >= 0.0 && d4 <= d3) {
    bary = vec3(0, 1, 0);
    return b;
  }
  precise float vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    precise float v = d1 / (d1 - d3);
    bary = vec3(1.0 - v, v, 0.0);
    precise vec3 r = a + v * ab;
    return r;
  }
  precise vec3 cp = p - c;
  float d5 = dot3(ab, cp), d6 = dot3(ac, cp);
  if (d6 >= 0.0 && d5 <= d6) {
    bary = vec3(0, 0, 1);
    return c;
  }
  precise float vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    precise float w = d2 / (d2 - d6);
    bary = vec3(1.0 - w, 0.0, w);
    precise vec3 r = a + w * ac;
    return r;
  }
  precise float va = d3 * d6 - d5 * d4;
  precise float d43 = d4 - d3;
  precise float d56 = d5 - d6;
  if (va <= 0.0 && d43 >= 0.0 && d56 >= 0.0) {
    precise float w = d43 / (d43 + d56);
    bary = vec3(0.0, 1.0 - w, w);
    precise vec3 r = b + w * (c - b);
    return r;
  }
  precise float denom = 1.0 / ((va + vb) + vc);
  precise float v = vb * denom;
  precise float w = vc * denom;
  precise float u = 1.0 - v - w;
  bary = vec3(u, v, w);
  precise vec3 r = a + ab * v + ac * w;
  return r;
}

vec3 q;
vec3 m;
float mm;

bool candidate(int t, bool use_filter) {
  vec3 nt = vec3(source_n[3 * t], source_n[3 * t + 1], source_n[3 * t + 2]);
  float nn = dot3(nt, nt);
  if (nn == 0.0) return false;
  if (!use_filter) return true;
  float d = dot3(m, nt);
  precise float dd = d * d;
  precise float rhs = pc.cos2 * (mm * nn);
  return d > 0.0 && dd >= rhs;
}

float dist2(int t, out vec3 foot, out vec3 bary) {
  foot = closest_point(q, vertex(source_f[3 * t]), vertex(source_f[3 * t + 1]), vertex(source_f[3 * t + 2]), bary);
  precise vec3 d = q - foot;
  return dot3(d, d);
}

// ref::box_distance2: squared distance from q to the box at chunk_boxes[6 * c] (0 inside).
float box_distance2(int c) {
  vec3 d;
  for (int a = 0; a < 3; ++a) {
    precise float lo = chunk_boxes[6 * c + a] - q[a];
    precise float hi = q[a] - chunk_boxes[6 * c + 3 + a];
    d[a] = max(max(lo, hi), 0.0);
  }
  return dot3(d, d);
}

// ref::skip_chunk.
bool skip_chunk(float box_d2, float limit) {
  precise float margin = limit + limit * 1e-4;
  precise float bound = margin + pc.tie_tolerance;
  return box_d2 > bound;
}

float best_agree, best_all;

// The candidates of the chunk starting at entry e (up to end) into best_all and best_agree.
void scan_chunk(int e, int end) {
  for (int k = e; k < min(end, e + kChunk); ++k) {
    int t = list_items[k];
    if (!candidate(t, false)) continue;
    vec3 foot, b;
    float d = dist2(t, foot, b);
    if (d < best_all) best_all = d;
    if (candidate(t, true) && d < best_agree) best_agree = d;
  }
}

vec3 apply_rows(int base, int stride, vec3 p, bool affine) {
  vec3 r;
  for (int i = 0; i < 3; ++i) {
    int row = base + i * stride;
    precise float s = maps[row] * p.x + maps[row + 1] * p.y;
    s = s + maps[row + 2] * p.z;
    if (affine) s = s + maps[row + 3];
    r[i] = s;
  }
  return r;
}

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.num_points) return;
  int list = lists[3 * i];
  int near_base = lists[3 * i + 1] * 24, far_base = lists[3 * i + 2] * 24;
  vec3 p = vec3(points[3 * i], points[3 * i + 1], points[3 * i + 2]);
  vec3 np = vec3(normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]);
  float w = blend[i];
  vec3 q_far = apply_rows(far_base, 4, p, true), m_far = apply_rows(far_base + 12, 3, np, false);
  precise vec3 dq = apply_rows(near_base, 4, p, true) - q_far;
  precise vec3 dm = apply_rows(near_base + 12, 3, np, false) - m_far;
  precise vec3 qq = q_far + w * dq;
  precise vec3 mq = m_far + w * dm;
  q = qq;
  m = mq;
  mm = dot3(m, m);
  int begin = list_offsets[list], end = list_offsets[list + 1];
  int chunk0 = chunk_base[list];
  int num_chunks = chunk_base[list + 1] - chunk0;
  int group0 = int(pc.num_chunks) + chunk_base[int(pc.num_lists) + 1 + list];  // its first group box
  int num_groups = (num_chunks + kGroup - 1) / kGroup;
  // One scan for the nearest agreeing candidate and the nearest of all, chunks (and groups of
  // them) that can improve neither skipped, a seed chunk first: the nearest chunk of the nearest
  // group (see cpu_reference/project.cpp).
  best_agree = kInf;
  best_all = kInf;
  int seed = -1, seed_group = -1;
  float seed_d2 = kInf;
  for (int g = 0; g < num_groups; ++g) {
    float b = box_distance2(group0 + g);
    if (b < seed_d2) {
      seed_d2 = b;
      seed_group = g;
    }
  }
  seed_d2 = kInf;
  if (seed_group >= 0) {
    for (int c = seed_group * kGroup; c < min(num_chunks, (seed_group + 1) * kGroup); ++c) {
      float b = box_distance2(chunk0 + c);
      if (b < seed_d2) {
        seed_d2 = b;
        seed = c;
      }
    }
  }
  if (seed >= 0) scan_chunk(begin + seed * kChunk, end);
  for (int g = 0; g < num_groups; ++g) {
    precise float detour_g = pc.detour_factor2 * best_all + pc.detour_add2;
    if (skip_chunk(box_distance2(group0 + g), max(best_all, min(best_agree, detour_g)))) continue;
    for (int c = g * kGroup; c < min(num_chunks, (g + 1) * kGroup); ++c) {
      if (c == seed) continue;
      precise float detour_now = pc.detour_factor2 * best_all + pc.detour_add2;
      float limit = max(best_all, min(best_agree, detour_now));
      if (skip_chunk(box_distance2(chunk0 + c), limit)) continue;
      scan_chunk(begin + c * kChunk, end);
    }
  }
  precise float detour = pc.detour_factor2 * best_all + pc.detour_add2;
  bool use_filter = best_agree != kInf && best_agree <= detour;
  float best = use_filter ? best_agree : best_all;
  int chosen = -1;
  vec3 bary = vec3(0.0);
  float offset = 0.0, distance = 0.0;
  if (best < kInf) {
    precise float threshold = best + pc.tie_tolerance;
    // Every chunk that can hold a candidate within the threshold; the lowest id wins (the
    // tie rule, ref::ProjectProblem::tie_tolerance).
    vec3 foot_chosen = vec3(0.0);
    for (int g = 0; g < num_groups; ++g) {
      if (skip_chunk(box_distance2(group0 + g), threshold)) continue;
      for (int c = g * kGroup; c < min(num_chunks, (g + 1) * kGroup); ++c) {
        if (skip_chunk(box_distance2(chunk0 + c), threshold)) continue;
        int e = begin + c * kChunk;
        for (int k = e; k < min(end, e + kChunk); ++k) {
          int t = list_items[k];
          if (chosen >= 0 && t > chosen) continue;
          if (!candidate(t, use_filter)) continue;
          vec3 foot, b;
          if (dist2(t, foot, b) <= threshold) {
            chosen = t;
            bary = b;
            foot_chosen = foot;
          }
        }
      }
    }
    if (chosen >= 0) {
      vec3 nt = vec3(source_n[3 * chosen], source_n[3 * chosen + 1], source_n[3 * chosen + 2]);
      precise vec3 d = q - foot_chosen;
      offset = dot3(d, nt) / sqrt(dot3(nt, nt));
      distance = sqrt(dot3(d, d));
    }
  }
  out_triangle[i] = chosen;
  out_floats[5 * i] = bary.x;
  out_floats[5 * i + 1] = bary.y;
  out_floats[5 * i + 2] = bary.z;
  out_floats[5 * i + 3] = offset;
  out_floats[5 * i + 4] = distance;
}
