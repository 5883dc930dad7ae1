// CPU reference (the specification) of shaders/tv_smooth.comp: Gaussian-weighted Total
// Variation smoothing of displacement fields (DESIGN §4, the paper's Eq. 8 paired with a data term).
//
// For one field d (#V x 3) with data d0 and fixed vertices F (the landmarks) it minimises
//   E(d) = 1/2 sum_i |d_i - d0_i|^2 + lambda sum_i sum_{j in N(i)} w_ij phi(|d_i - d_j|),   d_f = d0_f on F
// where N(i) holds the vertices 1..L rings from i, each once at its smallest ring distance l,
// w_ij = exp(-l^2 / (2 sigma^2)), and phi is |x| made smooth below eps (Huber:
// phi(x) = x for x >= eps, x^2/(2 eps) + eps/2 below), so that E is differentiable and
// phi(x) - |x| <= eps/2. N is symmetric (j in N(i) iff i in N(j)), so each pair counts twice.
//
// The iteration (IRLS, Jacobi style, every vertex at once from the previous iterate, double
// buffered):
//   c_ij  = 2 lambda w_ij / max(|d_i - d_j|, eps)
//   d_i' = (d0_i + sum_j c_ij d_j) / (1 + sum_j c_ij)        for i not fixed;  d_f' = d0_f.
// (The factor 2 is the pair counted from both ends.) Why the energy cannot rise: with the
// weights frozen at d, the quadratic Q(x) = 1/2|x - d0|^2 + lambda sum w |x_i - x_j|^2 /
// (2 max(|d_i - d_j|, eps)) + const lies above E and touches it at d (the Huber majoriser);
// the Jacobi step on Q's system M = I + L_c (D = its diagonal) lowers Q because
// 2D - M = I + (signless Laplacian of c) is positive definite; so E(d') <= Q(d') <= Q(d) = E(d).
// In float arithmetic the fall holds up to rounding.
//
// lambda and eps are given relative to each field's size: field s uses
// lambda_s = lambda * m_s and eps_s = eps * m_s with m_s = max_i |d0_i| (its largest
// displacement), so one setting suits a wink and a jaw opening, and target units do not matter.
#pragma once

#include <cstdint>
#include <vector>

#include "host/mesh/mesh.h"

namespace facexfer::ref {

struct TvSmoothOptions {
  int levels = 2;            // L: neighbour rings 1..L
  float sigma = 1.0f;        // Gaussian width over ring levels: w_1 = 0.61, w_2 = 0.14 at sigma 1
  // Strength, relative to each field's largest displacement (see above). The default keeps the
  // shape: on ICT FaceKit's jawOpen / mouthSmile_L / eyeBlink_R a clean shape changes by
  // e_disp 0.8 / 1.5 / 2.7 %, and 2 % noise drops to 0.68 / 0.68 / 0.77 of its RMS; 0.01 halves
  // the noise (0.41 / 0.35 / 0.63) but changes the clean shapes by 2.1 / 3.7 / 7.9 %
  // (tests/transfer/tv_smooth_test.cpp).
  float lambda = 0.002f;
  float eps = 1e-3f;         // Huber threshold, relative likewise (> 0)
  int iterations = 20;       // used by callers that run a fixed count (host/transfer)
  int max_neighbours = 64;   // cap on a vertex's list (see tv_neighbours)
};

// Checks the ranges above (levels >= 1, sigma > 0, lambda >= 0, eps > 0, iterations >= 0,
// max_neighbours >= 1); messages name the option.
Status validate_tv_options(const TvSmoothOptions& options);

// Weighted neighbour lists in CSR form: vertex i's neighbours are items[offsets[i]..offsets[i+1])
// with weights[...] = w_ij, in increasing (ring, vertex id).
struct TvNeighbours {
  std::vector<int32_t> offsets;  // #V + 1
  std::vector<int32_t> items;
  std::vector<float> weights;
};

// BFS from each vertex over mesh edges of F, to `levels` rings. The cap: a vertex keeps at most
// max_neighbours entries, the nearest rings first (a ring that does not fit whole is cut in
// increasing vertex id); then a pair is kept only when both ends kept it, which makes N
// symmetric and keeps every list within the cap. Rings of a few dozen vertices (L <= 3 on a
// regular mesh) are never cut at the default of 64; poles and huge fans are.
TvNeighbours tv_neighbours(const MatrixX3i& F, int64_t num_vertices, const TvSmoothOptions& options);

struct TvFieldParams {
  float lambda;  // lambda_s (absolute, mesh units)
  float eps;     // eps_s (absolute, > 0)
};
// lambda_s, eps_s per field (see above). A zero field gets lambda 0 and eps 1 (it stays zero).
std::vector<TvFieldParams> tv_field_params(const std::vector<MatrixX3f>& d0, const TvSmoothOptions& options);

// The packed layout the solvers work in (and shaders/tv_smooth.comp reads): #S fields of #V x 3
// side by side, element (vertex i, axis c, field s) at (3 i + c) * #S + s. One neighbour list
// then serves every field at once: the loop over fields vectorises here, and neighbouring GPU
// lanes read neighbouring floats. Preconditions: every field has the same number of rows.
std::vector<float> pack_fields(const std::vector<MatrixX3f>& fields);
std::vector<MatrixX3f> unpack_fields(const std::vector<float>& packed, int64_t num_vertices, size_t num_fields);
// The same into `out` (#S matrices after the call), reusing its matrices' storage where they have
// the right size already: on a machine where memory touched for the first time is slow (this
// VM: about 12 us per 4 KiB page), 57 fresh fields of 40k vertices cost more than unpacking them.
void unpack_fields_into(const std::vector<float>& packed, int64_t num_vertices, size_t num_fields,
                        std::vector<MatrixX3f>& out);

// Which loops tv_iterate_packed runs. kPlain: one loop over fields per neighbour, written for the
// compiler to vectorise (the text of the specification). kFastest: on x86-64 CPUs with AVX-512,
// the same operations in 16-lane blocks with the sums held in registers over a vertex's whole
// neighbour list (3.1x at 3 fields, 4.1-4.6x at 16, 1.8-2.1x at 57 on ICT FaceKit, 2-core
// Zen 5: bench/tv_smooth_bench); the plain loops elsewhere. The two give the same bits (tested).
enum class TvLoops { kFastest, kPlain };
// Whether kFastest runs other loops than kPlain on this CPU.
bool tv_blocked_loops_available();

// One iteration for every field: out = step(in), on packed fields (#V * 3 * #S floats; out is
// resized). `fixed` has #V entries (non-zero: fixed). Float arithmetic in the order of
// shaders/tv_smooth.comp, each (vertex, field) on its own: the same bits on any number of threads.
void tv_iterate_packed(const TvNeighbours& nbrs, const std::vector<uint8_t>& fixed,
                       const std::vector<TvFieldParams>& params, const std::vector<float>& d0,
                       const std::vector<float>& in, std::vector<float>& out, TvLoops loops = TvLoops::kFastest);
// The same on unpacked fields (packs, iterates, unpacks).
void tv_iterate(const TvNeighbours& nbrs, const std::vector<uint8_t>& fixed, const std::vector<TvFieldParams>& params,
                const std::vector<MatrixX3f>& d0, const std::vector<MatrixX3f>& in, std::vector<MatrixX3f>& out);

// Per-vertex energy terms 1/2|d_i - d0_i|^2 + lambda_s sum_j w_ij phi(|d_i - d_j|) in float
// (as the shader computes them), summed per field in double in vertex order: E(d) for each field.
// `loops` as for tv_iterate_packed: the same bits either way.
std::vector<double> tv_energy_packed(const TvNeighbours& nbrs, const std::vector<TvFieldParams>& params,
                                     const std::vector<float>& d0, const std::vector<float>& d,
                                     TvLoops loops = TvLoops::kFastest);
std::vector<double> tv_energy(const TvNeighbours& nbrs, const std::vector<TvFieldParams>& params,
                              const std::vector<MatrixX3f>& d0, const std::vector<MatrixX3f>& d);

// The CPU solver with the interface of kernels::TvSmoother: set up once, run many times.
class TvSmoother {
 public:
  // `fixed`: vertex ids held at their data (the landmarks), each in [0, #V).
  static Result<TvSmoother> create(const Mesh& mesh, const std::vector<int32_t>& fixed,
                                   const TvSmoothOptions& options = {});
  // The data d0 (each #V x 3); the iterate restarts from it.
  Status set_fields(const std::vector<MatrixX3f>& d0);
  void run(int iterations);
  std::vector<double> energy() const { return tv_energy_packed(nbrs_, params_, d0_, d_); }
  std::vector<MatrixX3f> fields() const { return unpack_fields(d_, num_vertices_, params_.size()); }
  void fields_into(std::vector<MatrixX3f>& out) const { unpack_fields_into(d_, num_vertices_, params_.size(), out); }
  const TvNeighbours& neighbours() const { return nbrs_; }
  const std::vector<TvFieldParams>& params() const { return params_; }

 private:
  TvSmoother() = default;
  TvSmoothOptions options_;
  int64_t num_vertices_ = 0;
  TvNeighbours nbrs_;
  std::vector<uint8_t> fixed_;
  std::vector<TvFieldParams> params_;
  std::vector<float> d0_, d_, scratch_;  // packed (pack_fields)
};

}  // namespace facexfer::ref
