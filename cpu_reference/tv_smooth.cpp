#include "cpu_reference/tv_smooth.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif
#include <string>
#include <type_traits>

#include "cpu_reference/parallel.h"
#include "host/mesh/adjacency.h"

namespace facexfer::ref {

Status validate_tv_options(const TvSmoothOptions& o) {
  if (o.levels < 1) return error("smoothing levels must be >= 1, got " + std::to_string(o.levels));
  if (!(o.sigma > 0) || !std::isfinite(o.sigma)) return error("smoothing sigma must be > 0, got " + std::to_string(o.sigma));
  if (!(o.lambda >= 0) || !std::isfinite(o.lambda))
    return error("smoothing lambda must be >= 0, got " + std::to_string(o.lambda));
  if (!(o.eps > 0) || !std::isfinite(o.eps)) return error("smoothing eps must be > 0, got " + std::to_string(o.eps));
  if (o.iterations < 0) return error("smoothing iterations must be >= 0, got " + std::to_string(o.iterations));
  if (o.max_neighbours < 1) return error("smoothing max neighbours must be >= 1, got " + std::to_string(o.max_neighbours));
  return ok_status();
}

TvNeighbours tv_neighbours(const MatrixX3i& F, int64_t nv, const TvSmoothOptions& options) {
  const Csr adj = vertex_neighbors(F, nv);
  const size_t cap = static_cast<size_t>(options.max_neighbours);
  std::vector<float> level_weight(options.levels + 1);
  for (int l = 1; l <= options.levels; ++l)
    level_weight[l] = std::exp(-float(l * l) / (2.0f * options.sigma * options.sigma));

  // Capped lists with their ring level, before symmetrisation, in one flat CSR (one vector per
  // vertex cost 40k allocations and their growth at 40k vertices).
  std::vector<int32_t> list_offsets(static_cast<size_t>(nv) + 1, 0), list_items, list_levels;
  list_items.reserve(static_cast<size_t>(nv) * std::min<size_t>(cap, 24));
  list_levels.reserve(list_items.capacity());
  std::vector<int32_t> stamp(nv, -1);
  std::vector<int32_t> frontier, next;
  for (int64_t i = 0; i < nv; ++i) {
    const size_t first = list_items.size();
    stamp[i] = static_cast<int32_t>(i);
    frontier.assign(1, static_cast<int32_t>(i));
    for (int l = 1; l <= options.levels && !frontier.empty() && list_items.size() - first < cap; ++l) {
      next.clear();
      for (int32_t u : frontier)
        for (int32_t k = adj.offsets[u]; k < adj.offsets[u + 1]; ++k) {
          const int32_t v = adj.items[k];
          if (stamp[v] == i) continue;
          stamp[v] = static_cast<int32_t>(i);
          next.push_back(v);
        }
      std::sort(next.begin(), next.end());
      for (int32_t v : next) {
        if (list_items.size() - first >= cap) break;
        list_items.push_back(v);
        list_levels.push_back(l);
      }
      std::swap(frontier, next);
    }
    list_offsets[static_cast<size_t>(i) + 1] = static_cast<int32_t>(list_items.size());
  }
  // Keep a pair only when both ends kept it (lists are sorted by (level, id); search linearly,
  // they are short).
  auto has = [&](int32_t a, int32_t b) {
    for (int32_t k = list_offsets[a]; k < list_offsets[a + 1]; ++k)
      if (list_items[k] == b) return true;
    return false;
  };
  TvNeighbours n;
  n.offsets.assign(nv + 1, 0);
  n.items.reserve(list_items.size());
  n.weights.reserve(list_items.size());
  for (int64_t i = 0; i < nv; ++i) {
    for (int32_t k = list_offsets[i]; k < list_offsets[i + 1]; ++k)
      if (has(list_items[k], static_cast<int32_t>(i))) {
        n.items.push_back(list_items[k]);
        n.weights.push_back(level_weight[list_levels[k]]);
      }
    n.offsets[i + 1] = static_cast<int32_t>(n.items.size());
  }
  return n;
}

std::vector<TvFieldParams> tv_field_params(const std::vector<MatrixX3f>& d0, const TvSmoothOptions& options) {
  std::vector<TvFieldParams> p;
  for (const MatrixX3f& d : d0) {
    const float m = d.rows() ? d.rowwise().norm().maxCoeff() : 0.0f;
    if (!(m > 0)) {
      p.push_back({0.0f, 1.0f});
    } else {
      p.push_back({options.lambda * m, options.eps * m});
    }
  }
  return p;
}

std::vector<float> pack_fields(const std::vector<MatrixX3f>& fields) {
  const size_t ns = fields.size();
  const int64_t nv = ns ? fields[0].rows() : 0;
  std::vector<float> p(static_cast<size_t>(nv) * 3 * ns);
  // Vertex-major, so that the writes run through p in order (field-major wrote one float per
  // cache line: 0.2 s for 57 fields on 40k vertices, as long as the 20 iterations' half).
  std::vector<const float*> src(ns);
  for (size_t s = 0; s < ns; ++s) {
    assert(fields[s].rows() == nv);
    src[s] = fields[s].data();
  }
  parallel_for(nv, 4096, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i)
      for (int c = 0; c < 3; ++c) {
        float* out = p.data() + (3 * static_cast<size_t>(i) + c) * ns;
        for (size_t s = 0; s < ns; ++s) out[s] = src[s][3 * i + c];
      }
  });
  return p;
}

std::vector<MatrixX3f> unpack_fields(const std::vector<float>& p, int64_t nv, size_t ns) {
  std::vector<MatrixX3f> out;
  unpack_fields_into(p, nv, ns, out);
  return out;
}

void unpack_fields_into(const std::vector<float>& p, int64_t nv, size_t ns, std::vector<MatrixX3f>& out) {
  assert(p.size() == static_cast<size_t>(nv) * 3 * ns);
  out.resize(ns);
  std::vector<float*> dst(ns);
  for (size_t s = 0; s < ns; ++s) {
    if (out[s].rows() != nv) out[s].resize(nv, 3);
    dst[s] = out[s].data();
  }
  parallel_for(nv, 4096, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i)
      for (int c = 0; c < 3; ++c) {
        const float* in = p.data() + (3 * static_cast<size_t>(i) + c) * ns;
        for (size_t s = 0; s < ns; ++s) dst[s][3 * i + c] = in[s];
      }
  });
}

namespace {

// Vertices per block the threads take in turn (parallel_for); a mesh of one block stays on the
// calling thread.
constexpr int64_t kBlock = 1024;

struct PackedParams {
  std::vector<float> two_lambda, lambda, eps;
  explicit PackedParams(const std::vector<TvFieldParams>& params) {
    for (const TvFieldParams& p : params) {
      lambda.push_back(p.lambda);
      two_lambda.push_back(2.0f * p.lambda);
      eps.push_back(p.eps);
    }
  }
};


// The loops over fields (s) are the inner ones and written to vectorise (plain functions of
// pointers, no branches but selects): the same operations per (vertex, field) as the shader,
// lane by lane. Built with -fno-math-errno so that sqrt is the instruction; IEEE sqrt and
// division either way.
// On x86-64 the hot loops are also built for AVX2 and picked at load time (8 lanes instead of
// SSE2's 4). AVX2 without FMA: the same IEEE operations, the same bits.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define FX_LANES __attribute__((target_clones("avx2", "default")))
#else
#define FX_LANES
#endif

// acc (sc, ax, ay, az; 4 * ns) += the terms of neighbour j (xj: its 3 * ns floats) of vertex i.
FX_LANES void iterate_neighbour(size_t ns, float w, const float* __restrict xi, const float* __restrict xj,
                                const float* __restrict tl, const float* __restrict ep, float* __restrict acc) {
  float* __restrict sc = acc;
  float* __restrict ax = acc + ns;
  float* __restrict ay = acc + 2 * ns;
  float* __restrict az = acc + 3 * ns;
  for (size_t s = 0; s < ns; ++s) {
    const float x = xj[s], y = xj[ns + s], z = xj[2 * ns + s];
    const float dx = x - xi[s], dy = y - xi[ns + s], dz = z - xi[2 * ns + s];
    const float r = std::sqrt(dx * dx + dy * dy + dz * dz);
    const float e = ep[s];
    const float c = tl[s] * w / (r < e ? e : r);  // std::max(r, e)
    sc[s] += c;
    ax[s] += c * x;
    ay[s] += c * y;
    az[s] += c * z;
  }
}

void iterate_finish(size_t ns, const float* __restrict x0, const float* __restrict acc, const float* __restrict tl,
                    float* __restrict xo) {
  for (size_t s = 0; s < ns; ++s) {
    const float inv = 1.0f / (1.0f + acc[s]);
    const bool keep = tl[s] == 0.0f;
    const float a = x0[s], b = x0[ns + s], c = x0[2 * ns + s];
    const float na = (a + acc[ns + s]) * inv, nb = (b + acc[2 * ns + s]) * inv, nc = (c + acc[3 * ns + s]) * inv;
    xo[s] = keep ? a : na;
    xo[ns + s] = keep ? b : nb;
    xo[2 * ns + s] = keep ? c : nc;
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
#define FX_HAVE_AVX512_LOOPS 1
// One vertex, every field, all its neighbours, with the sums in registers: each neighbour's
// index, weight and 3 x 16 floats are read once and nothing is stored until the vertex is done
// (the plain loops above load and store the 4 sums at every neighbour; that traffic, not the
// arithmetic, bounded them). Lane for lane the operations of iterate_neighbour and
// iterate_finish in the same order: mul, add, sqrt, the select, div, no FMA (the file is built
// with -ffp-contract=off, as AVX-512 brings FMA with it), so the bits are the plain loops'
// (TvIterate.BlockedLoopsGiveThePlainLoopsBits). Two exact rewrites: max(e, r) is the select
// r < e ? e : r (vmaxps returns its second operand unless the first is greater, NaN included),
// and t * w is computed again only when the weight changes (a list holds one weight per ring,
// in ring order). Full blocks of 16 fields use plain loads; only a last block of fewer fields
// (a count that is not a multiple of 16) masks its loads and stores (with the mask on every
// operation GCC reloaded the mask register at every neighbour). Together: one iteration at 16
// fields on ICT FaceKit 1.51 -> 1.01 ms (bench/tv_smooth_bench, 2-core Zen 5).
template <bool kFull>
__attribute__((target("avx512f"), always_inline)) inline __m512 load_block(const float* p, __mmask16 m) {
  return kFull ? _mm512_loadu_ps(p) : _mm512_maskz_loadu_ps(m, p);
}
template <bool kFull>
__attribute__((target("avx512f"), always_inline)) inline void store_block(float* p, __mmask16 m, __m512 v) {
  if (kFull)
    _mm512_storeu_ps(p, v);
  else
    _mm512_mask_storeu_ps(p, m, v);
}

// Neighbour j's values x, y, z (its 3 rows of the block at xj) and r = |d_j - d_i|, in the
// plain loops' order: (dx dx + dy dy) + dz dz, then sqrt. mask_sqrt with every lane: GCC 12's
// _mm512_sqrt_ps passes an uninitialised vector (-Wmaybe-uninitialized). Lanes past a last
// block's fields compute on zeros and are not stored.
template <bool kFull>
__attribute__((target("avx512f"), always_inline)) inline __m512 neighbour_distance(
    const float* xj, size_t ns, __mmask16 m, __m512 xix, __m512 xiy, __m512 xiz, __m512& x, __m512& y, __m512& z) {
  x = load_block<kFull>(xj, m);
  y = load_block<kFull>(xj + ns, m);
  z = load_block<kFull>(xj + 2 * ns, m);
  const __m512 dx = _mm512_sub_ps(x, xix), dy = _mm512_sub_ps(y, xiy), dz = _mm512_sub_ps(z, xiz);
  const __m512 q = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy)), _mm512_mul_ps(dz, dz));
  return _mm512_mask_sqrt_ps(q, __mmask16(0xffff), q);
}

template <bool kFull>
__attribute__((target("avx512f"), always_inline)) inline void iterate_block_avx512(
    const int32_t* __restrict items, const float* __restrict weights, int32_t k0, int32_t k1, size_t ns,
    const float* __restrict din, size_t oi, const float* __restrict x0, const float* __restrict tl,
    const float* __restrict ep, float* __restrict xo, size_t s0, __mmask16 m) {
  const auto load = [m](const float* p) __attribute__((target("avx512f"))) { return load_block<kFull>(p, m); };
  const __m512 one = _mm512_set1_ps(1.0f);
  const float* xi = din + oi + s0;
  const __m512 xix = load(xi), xiy = load(xi + ns), xiz = load(xi + 2 * ns);
  const __m512 e = load(ep + s0), t = load(tl + s0);
  __m512 sc = _mm512_setzero_ps(), ax = sc, ay = sc, az = sc, tw = sc;
  float w = std::numeric_limits<float>::quiet_NaN();  // unequal to the first weight
  const float* const base = din + s0;
  for (int32_t k = k0; k < k1; ++k) {
    __m512 x, y, z;
    const __m512 r =
        neighbour_distance<kFull>(base + 3 * ns * static_cast<size_t>(items[k]), ns, m, xix, xiy, xiz, x, y, z);
    if (weights[k] != w) {
      w = weights[k];
      tw = _mm512_mul_ps(t, _mm512_set1_ps(w));
    }
    // mask_max with every lane, for the reason neighbour_distance gives.
    const __m512 c = _mm512_div_ps(tw, _mm512_mask_max_ps(e, __mmask16(0xffff), e, r));
    sc = _mm512_add_ps(sc, c);
    ax = _mm512_add_ps(ax, _mm512_mul_ps(c, x));
    ay = _mm512_add_ps(ay, _mm512_mul_ps(c, y));
    az = _mm512_add_ps(az, _mm512_mul_ps(c, z));
  }
  const __m512 inv = _mm512_div_ps(one, _mm512_add_ps(one, sc));
  const __mmask16 keep = _mm512_cmp_ps_mask(t, _mm512_setzero_ps(), _CMP_EQ_OQ);  // a zero field
  const float* a0 = x0 + s0;
  const __m512 a = load(a0), b = load(a0 + ns), c = load(a0 + 2 * ns);
  float* o = xo + s0;
  store_block<kFull>(o, m, _mm512_mask_blend_ps(keep, _mm512_mul_ps(_mm512_add_ps(a, ax), inv), a));
  store_block<kFull>(o + ns, m, _mm512_mask_blend_ps(keep, _mm512_mul_ps(_mm512_add_ps(b, ay), inv), b));
  store_block<kFull>(o + 2 * ns, m, _mm512_mask_blend_ps(keep, _mm512_mul_ps(_mm512_add_ps(c, az), inv), c));
}

// Calls block(full, s0, mask) on the blocks of 16 fields covering ns: full (a
// std::bool_constant) for each whole block, then once with false and the lanes of a last,
// shorter block.
template <typename Block>
__attribute__((always_inline)) inline void for_each_block16(size_t ns, Block&& block) {
  size_t s0 = 0;
  for (; s0 + 16 <= ns; s0 += 16) block(std::true_type{}, s0, __mmask16(0xffff));
  if (s0 < ns) block(std::false_type{}, s0, __mmask16((1u << (ns - s0)) - 1u));
}

__attribute__((target("avx512f"))) void iterate_vertex_avx512(
    const int32_t* __restrict items, const float* __restrict weights, int32_t k0, int32_t k1, size_t ns,
    const float* __restrict din, size_t oi, const float* __restrict x0, const float* __restrict tl,
    const float* __restrict ep, float* __restrict xo) {
  for_each_block16(ns, [&](auto full, size_t s0, __mmask16 m) __attribute__((target("avx512f"))) {
    iterate_block_avx512<decltype(full)::value>(items, weights, k0, k1, ns, din, oi, x0, tl, ep, xo, s0, m);
  });
}

// The energy terms of one vertex for every field, as energy_neighbour and energy_finish
// compute them lane by lane (the same operations in the same order; 2 e and 0.5 e are the same
// products at every neighbour, so they are formed once), with the sum in registers.
template <bool kFull>
__attribute__((target("avx512f"), always_inline)) inline void energy_block_avx512(
    const int32_t* __restrict items, const float* __restrict weights, int32_t k0, int32_t k1, size_t ns,
    const float* __restrict d, size_t oi, const float* __restrict x0, const float* __restrict ep,
    const float* __restrict la, float* __restrict terms, size_t s0, __mmask16 m) {
  const auto load = [m](const float* p) __attribute__((target("avx512f"))) { return load_block<kFull>(p, m); };
  const float* xi = d + oi + s0;
  const __m512 xix = load(xi), xiy = load(xi + ns), xiz = load(xi + 2 * ns);
  const __m512 e = load(ep + s0);
  const __m512 two_e = _mm512_mul_ps(_mm512_set1_ps(2.0f), e), half_e = _mm512_mul_ps(_mm512_set1_ps(0.5f), e);
  __m512 tv = _mm512_setzero_ps();
  const float* const base = d + s0;
  for (int32_t k = k0; k < k1; ++k) {
    __m512 x, y, z;
    const __m512 r =
        neighbour_distance<kFull>(base + 3 * ns * static_cast<size_t>(items[k]), ns, m, xix, xiy, xiz, x, y, z);
    const __m512 huber = _mm512_add_ps(_mm512_div_ps(_mm512_mul_ps(r, r), two_e), half_e);
    const __m512 phi = _mm512_mask_blend_ps(_mm512_cmp_ps_mask(r, e, _CMP_GE_OQ), huber, r);  // r >= e ? r : huber
    tv = _mm512_add_ps(tv, _mm512_mul_ps(_mm512_set1_ps(weights[k]), phi));
  }
  const float* a0 = x0 + s0;
  const __m512 ex = _mm512_sub_ps(xix, load(a0)), ey = _mm512_sub_ps(xiy, load(a0 + ns)),
               ez = _mm512_sub_ps(xiz, load(a0 + 2 * ns));
  const __m512 sq = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(ex, ex), _mm512_mul_ps(ey, ey)), _mm512_mul_ps(ez, ez));
  store_block<kFull>(terms + s0, m,
                     _mm512_add_ps(_mm512_mul_ps(_mm512_set1_ps(0.5f), sq), _mm512_mul_ps(load(la + s0), tv)));
}

__attribute__((target("avx512f"))) void energy_vertex_avx512(const int32_t* __restrict items,
                                                             const float* __restrict weights, int32_t k0, int32_t k1,
                                                             size_t ns, const float* __restrict d, size_t oi,
                                                             const float* __restrict x0, const float* __restrict ep,
                                                             const float* __restrict la, float* __restrict terms) {
  for_each_block16(ns, [&](auto full, size_t s0, __mmask16 m) __attribute__((target("avx512f"))) {
    energy_block_avx512<decltype(full)::value>(items, weights, k0, k1, ns, d, oi, x0, ep, la, terms, s0, m);
  });
}

bool cpu_has_avx512() {
  static const bool has = __builtin_cpu_supports("avx512f");
  return has;
}
#else
bool cpu_has_avx512() { return false; }
#endif

// tv (ns) += w phi(|d_j - d_i|) per field.
FX_LANES void energy_neighbour(size_t ns, float w, const float* __restrict xi, const float* __restrict xj,
                               const float* __restrict ep, float* __restrict tv) {
  for (size_t s = 0; s < ns; ++s) {
    const float dx = xj[s] - xi[s], dy = xj[ns + s] - xi[ns + s], dz = xj[2 * ns + s] - xi[2 * ns + s];
    const float r = std::sqrt(dx * dx + dy * dy + dz * dz);
    const float e = ep[s];
    const float huber = r * r / (2.0f * e) + 0.5f * e;
    tv[s] += w * (r >= e ? r : huber);
  }
}

void energy_finish(size_t ns, const float* __restrict xi, const float* __restrict x0, const float* __restrict tv,
                   const float* __restrict la, float* __restrict t) {
  for (size_t s = 0; s < ns; ++s) {
    const float ex = xi[s] - x0[s], ey = xi[ns + s] - x0[ns + s], ez = xi[2 * ns + s] - x0[2 * ns + s];
    t[s] = 0.5f * (ex * ex + ey * ey + ez * ez) + la[s] * tv[s];
  }
}

}  // namespace

bool tv_blocked_loops_available() { return cpu_has_avx512(); }

void tv_iterate_packed(const TvNeighbours& nbrs, const std::vector<uint8_t>& fixed,
                       const std::vector<TvFieldParams>& params, const std::vector<float>& d0,
                       const std::vector<float>& in, std::vector<float>& out, TvLoops loops) {
  const int64_t nv = static_cast<int64_t>(fixed.size());
  const size_t ns = params.size();
  assert(in.size() == static_cast<size_t>(nv) * 3 * ns && d0.size() == in.size());
  out.resize(in.size());
  if (ns == 0) return;
  const PackedParams pp(params);
  const float* const din = in.data();
  const float* const dd0 = d0.data();
  float* const dout = out.data();
#ifdef FX_HAVE_AVX512_LOOPS
  if (loops == TvLoops::kFastest && cpu_has_avx512()) {
    parallel_for(nv, kBlock, [&](int64_t begin, int64_t end) {
      for (int64_t i = begin; i < end; ++i) {
        const size_t oi = 3 * static_cast<size_t>(i) * ns;
        if (fixed[i])
          std::copy_n(dd0 + oi, 3 * ns, dout + oi);
        else
          iterate_vertex_avx512(nbrs.items.data(), nbrs.weights.data(), nbrs.offsets[i], nbrs.offsets[i + 1], ns,
                                din, oi, dd0 + oi, pp.two_lambda.data(), pp.eps.data(), dout + oi);
      }
    });
    return;
  }
#endif
  parallel_for(nv, kBlock, [&](int64_t begin, int64_t end) {
    std::vector<float> acc(4 * ns);
    for (int64_t i = begin; i < end; ++i) {
      const size_t oi = 3 * static_cast<size_t>(i) * ns;
      if (fixed[i]) {
        std::copy_n(dd0 + oi, 3 * ns, dout + oi);
        continue;
      }
      std::fill(acc.begin(), acc.end(), 0.0f);
      for (int32_t k = nbrs.offsets[i]; k < nbrs.offsets[i + 1]; ++k)
        iterate_neighbour(ns, nbrs.weights[k], din + oi, din + 3 * static_cast<size_t>(nbrs.items[k]) * ns,
                          pp.two_lambda.data(), pp.eps.data(), acc.data());
      iterate_finish(ns, dd0 + oi, acc.data(), pp.two_lambda.data(), dout + oi);
    }
  });
}

void tv_iterate(const TvNeighbours& nbrs, const std::vector<uint8_t>& fixed, const std::vector<TvFieldParams>& params,
                const std::vector<MatrixX3f>& d0, const std::vector<MatrixX3f>& in, std::vector<MatrixX3f>& out) {
  std::vector<float> o;
  tv_iterate_packed(nbrs, fixed, params, pack_fields(d0), pack_fields(in), o);
  out = unpack_fields(o, static_cast<int64_t>(fixed.size()), in.size());
}

std::vector<double> tv_energy_packed(const TvNeighbours& nbrs, const std::vector<TvFieldParams>& params,
                                     const std::vector<float>& d0, const std::vector<float>& d, TvLoops loops) {
  const size_t ns = params.size();
  std::vector<double> e(ns, 0.0);
  const int64_t nv = static_cast<int64_t>(nbrs.offsets.size()) - 1;
  if (ns == 0 || nv <= 0) return e;
  assert(d.size() == static_cast<size_t>(nv) * 3 * ns && d0.size() == d.size());
  const PackedParams pp(params);
  // The float terms per (vertex, field) in parallel, then summed in vertex order: the same
  // double sums on any number of threads.
  std::vector<float> terms(static_cast<size_t>(nv) * ns);
  const float* const dd = d.data();
  const float* const dd0 = d0.data();
  bool blocked = false;
#ifdef FX_HAVE_AVX512_LOOPS
  if (loops == TvLoops::kFastest && cpu_has_avx512()) {
    parallel_for(nv, kBlock, [&](int64_t begin, int64_t end) {
      for (int64_t i = begin; i < end; ++i)
        energy_vertex_avx512(nbrs.items.data(), nbrs.weights.data(), nbrs.offsets[i], nbrs.offsets[i + 1], ns, dd,
                             3 * static_cast<size_t>(i) * ns, dd0 + 3 * static_cast<size_t>(i) * ns, pp.eps.data(),
                             pp.lambda.data(), terms.data() + static_cast<size_t>(i) * ns);
    });
    blocked = true;
  }
#endif
  if (!blocked) parallel_for(nv, kBlock, [&](int64_t begin, int64_t end) {
    std::vector<float> tv(ns);
    for (int64_t i = begin; i < end; ++i) {
      const size_t oi = 3 * static_cast<size_t>(i) * ns;
      std::fill(tv.begin(), tv.end(), 0.0f);
      for (int32_t k = nbrs.offsets[i]; k < nbrs.offsets[i + 1]; ++k)
        energy_neighbour(ns, nbrs.weights[k], dd + oi, dd + 3 * static_cast<size_t>(nbrs.items[k]) * ns,
                         pp.eps.data(), tv.data());
      energy_finish(ns, dd + oi, dd0 + oi, tv.data(), pp.lambda.data(), terms.data() + static_cast<size_t>(i) * ns);
    }
  });
  for (int64_t i = 0; i < nv; ++i)
    for (size_t s = 0; s < ns; ++s) e[s] += static_cast<double>(terms[static_cast<size_t>(i) * ns + s]);
  return e;
}

std::vector<double> tv_energy(const TvNeighbours& nbrs, const std::vector<TvFieldParams>& params,
                              const std::vector<MatrixX3f>& d0, const std::vector<MatrixX3f>& d) {
  return tv_energy_packed(nbrs, params, pack_fields(d0), pack_fields(d));
}

Result<TvSmoother> TvSmoother::create(const Mesh& mesh, const std::vector<int32_t>& fixed,
                                      const TvSmoothOptions& options) {
  FX_RETURN_IF_ERROR(validate_tv_options(options));
  TvSmoother t;
  t.options_ = options;
  t.num_vertices_ = mesh.num_vertices();
  t.nbrs_ = tv_neighbours(mesh.F, mesh.num_vertices(), options);
  t.fixed_.assign(mesh.num_vertices(), 0);
  for (int32_t v : fixed) {
    if (v < 0 || v >= mesh.num_vertices())
      return error("smoothing: fixed vertex " + std::to_string(v) + " outside the mesh's " +
                   std::to_string(mesh.num_vertices()) + " vertices");
    t.fixed_[v] = 1;
  }
  return t;
}

Status TvSmoother::set_fields(const std::vector<MatrixX3f>& d0) {
  for (size_t s = 0; s < d0.size(); ++s)
    if (d0[s].rows() != num_vertices_)
      return error("smoothing: field " + std::to_string(s) + " has " + std::to_string(d0[s].rows()) +
                   " rows, the mesh " + std::to_string(num_vertices_) + " vertices");
  params_ = tv_field_params(d0, options_);
  d0_ = pack_fields(d0);
  d_ = d0_;
  return ok_status();
}

void TvSmoother::run(int iterations) {
  for (int k = 0; k < iterations; ++k) {
    tv_iterate_packed(nbrs_, fixed_, params_, d0_, d_, scratch_);
    std::swap(d_, scratch_);
  }
}

}  // namespace facexfer::ref
