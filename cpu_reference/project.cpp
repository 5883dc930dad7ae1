#include "cpu_reference/project.h"

#include "cpu_reference/parallel.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

namespace facexfer::ref {

namespace {

// Dot product summed x, y, z in that order (the shader writes the same sum, `precise`).
float dot3(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  const float xy = a.x() * b.x() + a.y() * b.y();
  return xy + a.z() * b.z();
}

Eigen::Vector3f apply_rows(const float* m, int stride, const Eigen::Vector3f& p, bool affine) {
  Eigen::Vector3f q;
  for (int i = 0; i < 3; ++i) {
    const float* r = m + i * stride;
    float s = r[0] * p.x() + r[1] * p.y();
    s = s + r[2] * p.z();
    if (affine) s = s + r[3];
    q(i) = s;
  }
  return q;
}

// ProjectChunks::corners per chunk.
constexpr int kSoaStride = 12 * kProjectChunk;
static_assert(kProjectChunk == 8, "the AVX2 loop holds one chunk in a vector of 8 floats");

#if defined(__x86_64__) && defined(__GNUC__)
bool cpu_has_avx2() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
}

// Squared distances from q to a chunk's 8 triangles: closest_point_on_triangle lane for lane.
// Every region's foot point is formed and the first region whose test holds (in that function's
// order) is kept, so each lane does the float operations of the branch it would have taken, in
// the same order and without FMA (the file is built with -ffp-contract=off); the results of the
// other regions (divisions by zero among them) are discarded. Degenerate triangles and unused
// lanes give meaningless values the caller ignores.
#define FX_AVX2 __attribute__((target("avx2"), always_inline)) inline
using V8 = __m256;
FX_AVX2 V8 add(V8 a, V8 b) { return _mm256_add_ps(a, b); }
FX_AVX2 V8 sub(V8 a, V8 b) { return _mm256_sub_ps(a, b); }
FX_AVX2 V8 mul(V8 a, V8 b) { return _mm256_mul_ps(a, b); }
FX_AVX2 V8 le(V8 a, V8 b) { return _mm256_cmp_ps(a, b, _CMP_LE_OQ); }
FX_AVX2 V8 ge(V8 a, V8 b) { return _mm256_cmp_ps(a, b, _CMP_GE_OQ); }
FX_AVX2 V8 all3(V8 a, V8 b, V8 c) { return _mm256_and_ps(_mm256_and_ps(a, b), c); }
// dot3's order: (x * x' + y * y') + z * z'.
FX_AVX2 V8 dot(V8 ux, V8 uy, V8 uz, V8 vx, V8 vy, V8 vz) { return add(add(mul(ux, vx), mul(uy, vy)), mul(uz, vz)); }
#undef FX_AVX2

// Also the candidate and agreement tests of project per lane, as bit masks: nondegenerate
// (dot3(n, n) != 0) and agrees (d = dot3(m, n) > 0 and d * d >= cos2 * (mm * dot3(n, n))).
__attribute__((target("avx2"))) void chunk_distances_avx2(const float* __restrict s, const Eigen::Vector3f& q,
                                                         const Eigen::Vector3f& m, float mm, float cos2,
                                                         float* __restrict out, int* __restrict nondegenerate,
                                                         int* __restrict agrees) {
  using V = V8;
#define ld(k) _mm256_loadu_ps(s + (k) * kProjectChunk)
  const V zero = _mm256_setzero_ps();
  const V px = _mm256_set1_ps(q.x()), py = _mm256_set1_ps(q.y()), pz = _mm256_set1_ps(q.z());
  const V ax = ld(0), ay = ld(1), az = ld(2), bx = ld(3), by = ld(4), bz = ld(5), cx = ld(6), cy = ld(7), cz = ld(8);
  const V abx = sub(bx, ax), aby = sub(by, ay), abz = sub(bz, az);
  const V acx = sub(cx, ax), acy = sub(cy, ay), acz = sub(cz, az);
  const V d1 = dot(abx, aby, abz, sub(px, ax), sub(py, ay), sub(pz, az));
  const V d2 = dot(acx, acy, acz, sub(px, ax), sub(py, ay), sub(pz, az));
  const V bpx = sub(px, bx), bpy = sub(py, by), bpz = sub(pz, bz);
  const V d3 = dot(abx, aby, abz, bpx, bpy, bpz), d4 = dot(acx, acy, acz, bpx, bpy, bpz);
  const V vc = sub(mul(d1, d4), mul(d3, d2));
  const V cpx = sub(px, cx), cpy = sub(py, cy), cpz = sub(pz, cz);
  const V d5 = dot(abx, aby, abz, cpx, cpy, cpz), d6 = dot(acx, acy, acz, cpx, cpy, cpz);
  const V vb = sub(mul(d5, d2), mul(d1, d6));
  const V va = sub(mul(d3, d6), mul(d5, d4));
  const V d43 = sub(d4, d3), d56 = sub(d5, d6);
  const V r1 = _mm256_and_ps(le(d1, zero), le(d2, zero));
  const V r2 = _mm256_and_ps(ge(d3, zero), le(d4, d3));
  const V r3 = all3(le(vc, zero), ge(d1, zero), le(d3, zero));
  const V r4 = _mm256_and_ps(ge(d6, zero), le(d5, d6));
  const V r5 = all3(le(vb, zero), ge(d2, zero), le(d6, zero));
  const V r6 = all3(le(va, zero), ge(d43, zero), ge(d56, zero));
  // Interior: a + ab * v + ac * w, summed left to right.
  const V denom = _mm256_div_ps(_mm256_set1_ps(1.0f), add(add(va, vb), vc));
  const V v7 = mul(vb, denom), w7 = mul(vc, denom);
  V fx = add(add(ax, mul(abx, v7)), mul(acx, w7));
  V fy = add(add(ay, mul(aby, v7)), mul(acy, w7));
  V fz = add(add(az, mul(abz, v7)), mul(acz, w7));
  // Later takes win: they run in reverse priority.
#define take(m, x, y, z)            \
  do {                              \
    fx = _mm256_blendv_ps(fx, x, m); \
    fy = _mm256_blendv_ps(fy, y, m); \
    fz = _mm256_blendv_ps(fz, z, m); \
  } while (0)
  const V w6 = _mm256_div_ps(d43, add(d43, d56));  // edge bc: b + w * (c - b)
  take(r6, add(bx, mul(w6, sub(cx, bx))), add(by, mul(w6, sub(cy, by))), add(bz, mul(w6, sub(cz, bz))));
  const V w5 = _mm256_div_ps(d2, sub(d2, d6));  // edge ac: a + w * ac
  take(r5, add(ax, mul(w5, acx)), add(ay, mul(w5, acy)), add(az, mul(w5, acz)));
  take(r4, cx, cy, cz);
  const V v3 = _mm256_div_ps(d1, sub(d1, d3));  // edge ab: a + v * ab
  take(r3, add(ax, mul(v3, abx)), add(ay, mul(v3, aby)), add(az, mul(v3, abz)));
  take(r2, bx, by, bz);
  take(r1, ax, ay, az);
  const V dx = sub(px, fx), dy = sub(py, fy), dz = sub(pz, fz);
  _mm256_storeu_ps(out, dot(dx, dy, dz, dx, dy, dz));
  const V nx = ld(9), ny = ld(10), nz = ld(11);
  const V nn = dot(nx, ny, nz, nx, ny, nz);
  const V md = dot(_mm256_set1_ps(m.x()), _mm256_set1_ps(m.y()), _mm256_set1_ps(m.z()), nx, ny, nz);
  const V ok = _mm256_cmp_ps(nn, zero, _CMP_NEQ_UQ);  // scalar !=: true for NaN too
  *nondegenerate = _mm256_movemask_ps(ok);
  const V agree = _mm256_and_ps(_mm256_cmp_ps(md, zero, _CMP_GT_OQ),
                                ge(mul(md, md), mul(_mm256_set1_ps(cos2), mul(_mm256_set1_ps(mm), nn))));
  *agrees = _mm256_movemask_ps(_mm256_and_ps(ok, agree));
#undef take
#undef ld
}
#else
bool cpu_has_avx2() { return false; }
#endif

// The candidates within the tie tolerance of the best so far (of all candidates, or of the
// agreeing ones): the best only falls, so every candidate within the final threshold is among
// them when the scan ends (one that fell out, or never got in, was farther than an earlier,
// larger threshold), and the tie rule needs no second scan. A point with more such candidates
// than fit (a vertex of valence above kNear at the same distance from all its triangles) falls
// back to a second scan, with the same result.
struct NearSet {
  static constexpr int kNear = 16;
  struct Near {
    int32_t t;
    float d;
  };
  Near items[kNear];
  int count = 0;
  bool overflow = false;
  float best = 1e38f;  // the shader's kInf
  void add(int32_t t, float d, float tol) {
    if (d < best) {
      best = d;
      int kept = 0;
      for (int k = 0; k < count; ++k)
        if (items[k].d <= best + tol) items[kept++] = items[k];
      count = kept;
    }
    if (!(d <= best + tol)) return;
    if (count == kNear) {
      overflow = true;
      return;
    }
    items[count++] = {t, d};
  }
};

}  // namespace

bool project_simd_loops_available() { return cpu_has_avx2(); }

MatrixX3f triangle_cross_normals(const MatrixX3f& V, const MatrixX3i& F) {
  MatrixX3f N(F.rows(), 3);
  for (Eigen::Index t = 0; t < F.rows(); ++t) {
    const Eigen::Vector3f a = V.row(F(t, 0)), b = V.row(F(t, 1)), c = V.row(F(t, 2));
    const Eigen::Vector3f e1 = b - a, e2 = c - a;
    N.row(t) << e1.y() * e2.z() - e1.z() * e2.y(), e1.z() * e2.x() - e1.x() * e2.z(),
        e1.x() * e2.y() - e1.y() * e2.x();
  }
  return N;
}

Eigen::Vector3f closest_point_on_triangle(const Eigen::Vector3f& p, const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                                          const Eigen::Vector3f& c, Eigen::Vector3f* bary) {
  const Eigen::Vector3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = dot3(ab, ap), d2 = dot3(ac, ap);
  if (d1 <= 0 && d2 <= 0) {
    *bary = {1, 0, 0};
    return a;
  }
  const Eigen::Vector3f bp = p - b;
  const float d3 = dot3(ab, bp), d4 = dot3(ac, bp);
  if (d3 >= 0 && d4 <= d3) {
    *bary = {0, 1, 0};
    return b;
  }
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const float v = d1 / (d1 - d3);
    *bary = {1 - v, v, 0};
    return a + v * ab;
  }
  const Eigen::Vector3f cp = p - c;
  const float d5 = dot3(ab, cp), d6 = dot3(ac, cp);
  if (d6 >= 0 && d5 <= d6) {
    *bary = {0, 0, 1};
    return c;
  }
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const float w = d2 / (d2 - d6);
    *bary = {1 - w, 0, w};
    return a + w * ac;
  }
  const float va = d3 * d6 - d5 * d4;
  const float d43 = d4 - d3, d56 = d5 - d6;
  if (va <= 0 && d43 >= 0 && d56 >= 0) {
    const float w = d43 / (d43 + d56);
    *bary = {0, 1 - w, w};
    return b + w * (c - b);
  }
  const float denom = 1 / ((va + vb) + vc);
  const float v = vb * denom, w = vc * denom;
  *bary = {1 - v - w, v, w};
  return a + ab * v + ac * w;
}

ProjectChunks project_chunks(const ProjectProblem& pr, bool with_corners) {
  ProjectChunks c;
  const size_t lists = pr.candidates.offsets.empty() ? 0 : pr.candidates.offsets.size() - 1;
  c.base.assign(lists + 1, 0);
  for (size_t l = 0; l < lists; ++l) {
    const int32_t len = pr.candidates.offsets[l + 1] - pr.candidates.offsets[l];
    c.base[l + 1] = c.base[l] + (len + kProjectChunk - 1) / kProjectChunk;
  }
  c.boxes.resize(static_cast<size_t>(c.base[lists]) * 6);
  for (size_t l = 0; l < lists; ++l) {
    const int32_t begin = pr.candidates.offsets[l], end = pr.candidates.offsets[l + 1];
    for (int32_t k = 0; begin + k * kProjectChunk < end; ++k) {
      float* box = c.boxes.data() + static_cast<size_t>(c.base[l] + k) * 6;
      const float inf = std::numeric_limits<float>::infinity();
      for (int a = 0; a < 3; ++a) {
        box[a] = inf;
        box[3 + a] = -inf;
      }
      for (int32_t e = begin + k * kProjectChunk; e < std::min(end, begin + (k + 1) * kProjectChunk); ++e) {
        const int32_t t = pr.candidates.items[e];
        const Eigen::Vector3f n = pr.source_normals.row(t);
        if (dot3(n, n) == 0) continue;  // never a candidate
        for (int j = 0; j < 3; ++j)
          for (int a = 0; a < 3; ++a) {
            box[a] = std::min(box[a], pr.source_V(pr.source_F(t, j), a));
            box[3 + a] = std::max(box[3 + a], pr.source_V(pr.source_F(t, j), a));
          }
      }
    }
  }
  if (with_corners) c.corners.assign(static_cast<size_t>(c.base[lists]) * kSoaStride, 0.0f);
  for (size_t l = 0; with_corners && l < lists; ++l) {
    const int32_t begin = pr.candidates.offsets[l], end = pr.candidates.offsets[l + 1];
    for (int32_t e = begin; e < end; ++e) {
      const int32_t t = pr.candidates.items[e];
      float* s = c.corners.data() + static_cast<size_t>(c.base[l] + (e - begin) / kProjectChunk) * kSoaStride +
                 (e - begin) % kProjectChunk;
      for (int k = 0; k < 3; ++k)
        for (int a = 0; a < 3; ++a) s[(3 * k + a) * kProjectChunk] = pr.source_V(pr.source_F(t, k), a);
      for (int a = 0; a < 3; ++a) s[(9 + a) * kProjectChunk] = pr.source_normals(t, a);
    }
  }
  c.group_base.assign(lists + 1, 0);
  for (size_t l = 0; l < lists; ++l) {
    const int32_t chunks = c.base[l + 1] - c.base[l];
    c.group_base[l + 1] = c.group_base[l] + (chunks + kProjectGroup - 1) / kProjectGroup;
  }
  c.group_boxes.resize(static_cast<size_t>(c.group_base[lists]) * 6);
  for (size_t l = 0; l < lists; ++l) {
    const int32_t chunks = c.base[l + 1] - c.base[l];
    for (int32_t g = 0; g * kProjectGroup < chunks; ++g) {
      float* box = c.group_boxes.data() + static_cast<size_t>(c.group_base[l] + g) * 6;
      for (int a = 0; a < 3; ++a) {
        box[a] = std::numeric_limits<float>::infinity();
        box[3 + a] = -std::numeric_limits<float>::infinity();
      }
      for (int32_t k = g * kProjectGroup; k < std::min(chunks, (g + 1) * kProjectGroup); ++k) {
        const float* cb = c.boxes.data() + static_cast<size_t>(c.base[l] + k) * 6;
        for (int a = 0; a < 3; ++a) {
          box[a] = std::min(box[a], cb[a]);
          box[3 + a] = std::max(box[3 + a], cb[3 + a]);
        }
      }
    }
  }
  return c;
}

float box_distance2(const float* box, const Eigen::Vector3f& q) {
  Eigen::Vector3f d;
  for (int a = 0; a < 3; ++a) {
    const float lo = box[a] - q(a), hi = q(a) - box[3 + a];
    d(a) = std::max(std::max(lo, hi), 0.0f);
  }
  return dot3(d, d);
}

void project(const ProjectProblem& pr, ProjectResult& out, ProjectLoops loops) {
  const Eigen::Index n = pr.points.rows();
  assert(pr.normals.rows() == n && static_cast<Eigen::Index>(pr.list.size()) == n);
  out.triangle.assign(static_cast<size_t>(n), -1);
  out.bary.setZero(n, 3);
  out.offset.assign(static_cast<size_t>(n), 0.0f);
  out.distance.assign(static_cast<size_t>(n), 0.0f);
  // The shader's kInf: larger than any squared distance that matters, and a literal GLSL accepts.
  const float inf = 1e38f;
  auto corner = [&](int32_t t, int k) -> Eigen::Vector3f { return pr.source_V.row(pr.source_F(t, k)); };
  const ProjectChunks built = pr.chunks.base.empty() ? project_chunks(pr) : ProjectChunks{};
  const ProjectChunks& chunks = pr.chunks.base.empty() ? built : pr.chunks;
  const bool simd = loops == ProjectLoops::kFastest && cpu_has_avx2() &&
                    chunks.corners.size() == static_cast<size_t>(chunks.base.back()) * kSoaStride;
  (void)simd;  // read only where the vector loops exist
  const std::vector<float>& soa = chunks.corners;
  parallel_for(n, 64, [&](int64_t first, int64_t last) {
    std::vector<float> group_d2s;  // this point's group box distances, computed once
    for (Eigen::Index i = first; i < last; ++i) {
      const int32_t list = pr.list[i];
      const float* near = pr.maps.data() + static_cast<size_t>(pr.near_map[i]) * kProjectMapStride;
      const float* far = pr.maps.data() + static_cast<size_t>(pr.far_map[i]) * kProjectMapStride;
      const Eigen::Vector3f p = pr.points.row(i).transpose(), np = pr.normals.row(i).transpose();
      const float w = pr.blend[i];
      const Eigen::Vector3f q_far = apply_rows(far, 4, p, true), m_far = apply_rows(far + 12, 3, np, false);
      const Eigen::Vector3f dq = apply_rows(near, 4, p, true) - q_far;
      const Eigen::Vector3f dm = apply_rows(near + 12, 3, np, false) - m_far;
      const Eigen::Vector3f q = q_far + w * dq, m = m_far + w * dm;
      const float mm = dot3(m, m);
      const int32_t begin = pr.candidates.offsets[list], end = pr.candidates.offsets[list + 1];
      auto nondegenerate = [&](int32_t t) {
        const Eigen::Vector3f nt = pr.source_normals.row(t);
        return dot3(nt, nt) != 0;
      };
      auto agrees = [&](int32_t t) {  // precondition: t non-degenerate
        const Eigen::Vector3f nt = pr.source_normals.row(t);
        const float nn = dot3(nt, nt);
        const float d = dot3(m, nt);
        return d > 0 && d * d >= pr.cos2 * (mm * nn);
      };
      auto dist2 = [&](int32_t t, Eigen::Vector3f* foot, Eigen::Vector3f* bary) {
        *foot = closest_point_on_triangle(q, corner(t, 0), corner(t, 1), corner(t, 2), bary);
        const Eigen::Vector3f d = q - *foot;
        return dot3(d, d);
      };
      const int32_t chunk0 = chunks.base[static_cast<size_t>(list)];
      const int32_t group0 = chunks.group_base[static_cast<size_t>(list)];
      const int32_t num_chunks = chunks.base[static_cast<size_t>(list) + 1] - chunk0;
      // Chunk c (0-based in the list) covers entries begin + c * kProjectChunk ...; group g its
      // chunks g * kProjectGroup ... A group's box holds its chunks', so a group is skipped
      // exactly when all of its chunks would be.
      auto chunk_d2 = [&](int32_t c) {
        return box_distance2(chunks.boxes.data() + static_cast<size_t>(chunk0 + c) * 6, q);
      };
      const int32_t num_groups = (num_chunks + kProjectGroup - 1) / kProjectGroup;
      group_d2s.resize(static_cast<size_t>(num_groups));
      for (int32_t g = 0; g < num_groups; ++g)
        group_d2s[static_cast<size_t>(g)] =
            box_distance2(chunks.group_boxes.data() + static_cast<size_t>(group0 + g) * 6, q);
      auto group_end = [&](int32_t g) { return std::min(num_chunks, (g + 1) * kProjectGroup); };

      NearSet all, agree;  // every candidate, and those whose normal agrees

      // One scan for the nearest agreeing candidate and the nearest of all. A chunk is skipped
      // when it can improve neither: farther than the nearest of all so far, and farther than
      // the nearest agreeing one so far or than the detour limit (an agreeing candidate beyond
      // that cannot make the filter hold, nor be the nearest agreeing one when it holds). The
      // bounds only tighten, so the outcome does not depend on the order chunks are scanned in:
      // a seed chunk goes first (the nearest chunk of the nearest group, the first of equally
      // near ones), so that the others meet tight bounds, then the rest.
      // A non-degenerate candidate at squared distance d, and whether its normal agrees.
      auto consider = [&](int32_t t, float d, bool agreeing) {
        all.add(t, d, pr.tie_tolerance);
        if (agreeing) agree.add(t, d, pr.tie_tolerance);
      };
      auto scan = [&](int32_t c) {
        const int32_t e = begin + c * kProjectChunk, count = std::min(end - e, kProjectChunk);
#if defined(__x86_64__) && defined(__GNUC__)
        if (simd) {
          float d[kProjectChunk];
          int usable = 0, agreeing = 0;
          chunk_distances_avx2(soa.data() + static_cast<size_t>(chunk0 + c) * kSoaStride, q, m, mm, pr.cos2, d, &usable,
                               &agreeing);
          for (int32_t k = 0; k < count; ++k)
            if (usable >> k & 1) consider(pr.candidates.items[e + k], d[k], agreeing >> k & 1);
          return;
        }
#endif
        for (int32_t k = e; k < e + count; ++k) {
          const int32_t t = pr.candidates.items[k];
          if (!nondegenerate(t)) continue;
          Eigen::Vector3f foot, bary;
          consider(t, dist2(t, &foot, &bary), agrees(t));
        }
      };
      int32_t seed = -1, seed_group = -1;
      float seed_d2 = inf;
      for (int32_t g = 0; g < num_groups; ++g) {
        if (group_d2s[static_cast<size_t>(g)] < seed_d2) {
          seed_d2 = group_d2s[static_cast<size_t>(g)];
          seed_group = g;
        }
      }
      seed_d2 = inf;
      for (int32_t c = seed_group * kProjectGroup; seed_group >= 0 && c < group_end(seed_group); ++c) {
        const float b = chunk_d2(c);
        if (b < seed_d2) {
          seed_d2 = b;
          seed = c;
        }
      }
      if (seed >= 0) scan(seed);
      for (int32_t g = 0; g < num_groups; ++g) {
        auto limit = [&] {
          return std::max(all.best, std::min(agree.best, pr.detour_factor2 * all.best + pr.detour_add2));
        };
        if (skip_chunk(group_d2s[static_cast<size_t>(g)], limit(), pr.tie_tolerance)) continue;
        for (int32_t c = g * kProjectGroup; c < group_end(g); ++c) {
          if (c == seed || skip_chunk(chunk_d2(c), limit(), pr.tie_tolerance)) continue;
          scan(c);
        }
      }
      const float best_agree = agree.best, best_all = all.best;
      const bool filter = best_agree != inf && best_agree <= pr.detour_factor2 * best_all + pr.detour_add2;
      const float best = filter ? best_agree : best_all;
      if (best == inf) continue;  // next point
      const float threshold = best + pr.tie_tolerance;
      // Tie rule: of the candidates within the threshold, the lowest id.
      int32_t chosen = -1;
      Eigen::Vector3f foot, bary;
      const NearSet& near_set = filter ? agree : all;
      if (!near_set.overflow) {
        for (int k = 0; k < near_set.count; ++k) {
          const NearSet::Near& x = near_set.items[k];
          if (x.d <= threshold && (chosen < 0 || x.t < chosen)) chosen = x.t;
        }
        if (chosen >= 0) dist2(chosen, &foot, &bary);
      } else {
        // Every chunk that can hold a candidate within the threshold, again.
        for (int32_t g = 0; g < num_groups; ++g) {
          if (skip_chunk(group_d2s[static_cast<size_t>(g)], threshold, pr.tie_tolerance)) continue;
          for (int32_t c = g * kProjectGroup; c < group_end(g); ++c) {
            if (skip_chunk(chunk_d2(c), threshold, pr.tie_tolerance)) continue;
            const int32_t e = begin + c * kProjectChunk;
            for (int32_t k = e; k < std::min(end, e + kProjectChunk); ++k) {
              const int32_t t = pr.candidates.items[k];
              if (chosen >= 0 && t > chosen) continue;
              if (!nondegenerate(t) || (filter && !agrees(t))) continue;
              Eigen::Vector3f f, b;
              if (dist2(t, &f, &b) <= threshold) {
                chosen = t;
                foot = f;
                bary = b;
              }
            }
          }
        }
      }
      if (chosen < 0) continue;  // (cannot happen: the best one is within the threshold)
      out.triangle[i] = chosen;
      out.bary.row(i) = bary.transpose();
      const Eigen::Vector3f nt = pr.source_normals.row(chosen);
      const Eigen::Vector3f d = q - foot;
      out.offset[i] = dot3(d, nt) / std::sqrt(dot3(nt, nt));
      out.distance[i] = std::sqrt(dot3(d, d));
    }
  });
}

}  // namespace facexfer::ref
