#include "cpu_reference/tv_smooth.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <string>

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

  // Capped lists with their ring level, before symmetrisation.
  std::vector<std::vector<std::pair<int32_t, int32_t>>> lists(nv);  // (vertex, level)
  std::vector<int32_t> stamp(nv, -1);
  std::vector<int32_t> frontier, next;
  for (int64_t i = 0; i < nv; ++i) {
    auto& list = lists[i];
    stamp[i] = static_cast<int32_t>(i);
    frontier.assign(1, static_cast<int32_t>(i));
    for (int l = 1; l <= options.levels && !frontier.empty() && list.size() < cap; ++l) {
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
        if (list.size() >= cap) break;
        list.emplace_back(v, l);
      }
      std::swap(frontier, next);
    }
  }
  // Keep a pair only when both ends kept it (lists are sorted by (level, id); search linearly,
  // they are short).
  auto has = [&](int32_t a, int32_t b) {
    for (const auto& e : lists[a])
      if (e.first == b) return true;
    return false;
  };
  TvNeighbours n;
  n.offsets.assign(nv + 1, 0);
  for (int64_t i = 0; i < nv; ++i) {
    for (const auto& [j, l] : lists[i])
      if (has(j, static_cast<int32_t>(i))) {
        n.items.push_back(j);
        n.weights.push_back(level_weight[l]);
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

void tv_iterate(const TvNeighbours& nbrs, const std::vector<uint8_t>& fixed, const std::vector<TvFieldParams>& params,
                const std::vector<MatrixX3f>& d0, const std::vector<MatrixX3f>& in, std::vector<MatrixX3f>& out) {
  const int64_t nv = static_cast<int64_t>(fixed.size());
  out.resize(in.size());
  for (size_t s = 0; s < in.size(); ++s) {
    assert(in[s].rows() == nv && d0[s].rows() == nv);
    const MatrixX3f& d = in[s];
    MatrixX3f& o = out[s];
    o.resize(nv, 3);
    const float two_lambda = 2.0f * params[s].lambda, eps = params[s].eps;
    for (int64_t i = 0; i < nv; ++i) {
      if (fixed[i] || two_lambda == 0.0f) {
        o.row(i) = d0[s].row(i);
        continue;
      }
      const float xi = d(i, 0), yi = d(i, 1), zi = d(i, 2);
      float sc = 0.0f, ax = 0.0f, ay = 0.0f, az = 0.0f;
      for (int32_t k = nbrs.offsets[i]; k < nbrs.offsets[i + 1]; ++k) {
        const int32_t j = nbrs.items[k];
        const float xj = d(j, 0), yj = d(j, 1), zj = d(j, 2);
        const float dx = xj - xi, dy = yj - yi, dz = zj - zi;
        const float r = std::sqrt(dx * dx + dy * dy + dz * dz);
        const float c = two_lambda * nbrs.weights[k] / std::max(r, eps);
        sc += c;
        ax += c * xj;
        ay += c * yj;
        az += c * zj;
      }
      const float inv = 1.0f / (1.0f + sc);
      o(i, 0) = (d0[s](i, 0) + ax) * inv;
      o(i, 1) = (d0[s](i, 1) + ay) * inv;
      o(i, 2) = (d0[s](i, 2) + az) * inv;
    }
  }
}

std::vector<double> tv_energy(const TvNeighbours& nbrs, const std::vector<TvFieldParams>& params,
                              const std::vector<MatrixX3f>& d0, const std::vector<MatrixX3f>& d) {
  std::vector<double> e(d.size(), 0.0);
  const int64_t nv = static_cast<int64_t>(nbrs.offsets.size()) - 1;
  for (size_t s = 0; s < d.size(); ++s) {
    const float lambda = params[s].lambda, eps = params[s].eps;
    double sum = 0.0;
    for (int64_t i = 0; i < nv; ++i) {
      const float ex = d[s](i, 0) - d0[s](i, 0), ey = d[s](i, 1) - d0[s](i, 1), ez = d[s](i, 2) - d0[s](i, 2);
      float tv = 0.0f;
      for (int32_t k = nbrs.offsets[i]; k < nbrs.offsets[i + 1]; ++k) {
        const int32_t j = nbrs.items[k];
        const float dx = d[s](j, 0) - d[s](i, 0), dy = d[s](j, 1) - d[s](i, 1), dz = d[s](j, 2) - d[s](i, 2);
        const float r = std::sqrt(dx * dx + dy * dy + dz * dz);
        const float phi = r >= eps ? r : r * r / (2.0f * eps) + 0.5f * eps;
        tv += nbrs.weights[k] * phi;
      }
      sum += static_cast<double>(0.5f * (ex * ex + ey * ey + ez * ez) + lambda * tv);
    }
    e[s] = sum;
  }
  return e;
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

Status TvSmoother::set_fields(std::vector<MatrixX3f> d0) {
  for (size_t s = 0; s < d0.size(); ++s)
    if (d0[s].rows() != num_vertices_)
      return error("smoothing: field " + std::to_string(s) + " has " + std::to_string(d0[s].rows()) +
                   " rows, the mesh " + std::to_string(num_vertices_) + " vertices");
  params_ = tv_field_params(d0, options_);
  d_ = d0;
  d0_ = std::move(d0);
  return ok_status();
}

void TvSmoother::run(int iterations) {
  for (int k = 0; k < iterations; ++k) {
    tv_iterate(nbrs_, fixed_, params_, d0_, d_, scratch_);
    std::swap(d_, scratch_);
  }
}

}  // namespace facexfer::ref
