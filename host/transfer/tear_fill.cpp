#include "host/transfer/tear_fill.h"

#include <algorithm>
#include <cmath>

#include "cpu_reference/parallel.h"
#include "host/mapping/build_mapping.h"

namespace facexfer::transfer {

std::vector<int32_t> torn_vertices(const Mapping& mapping, const Mesh& source, const Landmarks& source_landmarks,
                                   const Mesh& target, const Csr& nbr, const TearFillOptions& options) {
  const int64_t nv = target.num_vertices();
  const MatrixX3f on_source = mapping::mapped_positions(mapping, source);
  // Edge length ratios source / target, each edge once. Their median is the faces' scale (units
  // and size: 1.24 on the ground-truth person), so a tear is measured against it.
  std::vector<std::pair<int32_t, int32_t>> edges;
  std::vector<double> ratio;
  for (int32_t v = 0; v < nv; ++v)
    for (int32_t k = nbr.offsets[v]; k < nbr.offsets[v + 1]; ++k) {
      const int32_t u = nbr.items[k];
      if (u < v) continue;
      const double t = (target.V.row(u) - target.V.row(v)).cast<double>().norm();
      const double s = (on_source.row(u) - on_source.row(v)).cast<double>().norm();
      edges.emplace_back(v, u);
      ratio.push_back(t > 0 ? s / t : (s > 0 ? INFINITY : 1.0));  // NaN: an unmapped end
    }
  std::vector<char> flag(static_cast<size_t>(nv), 0);
  std::vector<double> finite;
  for (double r : ratio)
    if (std::isfinite(r)) finite.push_back(r);
  if (finite.empty()) return {};
  std::nth_element(finite.begin(), finite.begin() + finite.size() / 2, finite.end());
  const double limit = options.ratio * finite[finite.size() / 2];
  for (size_t e = 0; e < edges.size(); ++e)
    if (!(ratio[e] <= limit)) flag[edges[e].first] = flag[edges[e].second] = 1;
  for (int r = 0; r < options.rings; ++r) {
    std::vector<char> grown = flag;
    for (int32_t v = 0; v < nv; ++v)
      if (flag[v])
        for (int32_t k = nbr.offsets[v]; k < nbr.offsets[v + 1]; ++k) grown[nbr.items[k]] = 1;
    flag.swap(grown);
  }
  // Not near the lips or the lids, in source units relative to the source's eye-corner distance.
  if (source_landmarks.points.size() == static_cast<size_t>(kNumLandmarks)) {
    const double eye = (value_at(source.V, source.F, source_landmarks.points[45]) -
                        value_at(source.V, source.F, source_landmarks.points[36]))
                           .norm();
    const double d2 = std::pow(options.lip_distance * eye, 2);
    std::vector<Eigen::Vector3f> lips;  // and lids: both openings, where the two sides part
    for (int i = 36; i < 68; ++i) lips.push_back(value_at(source.V, source.F, source_landmarks.points[i]));
    for (int32_t v = 0; v < nv; ++v) {
      if (!flag[v] || !on_source.row(v).allFinite()) continue;
      for (const Eigen::Vector3f& p : lips)
        if ((on_source.row(v).transpose() - p).cast<double>().squaredNorm() < d2) flag[v] = 0;
    }
  }
  for (int32_t v : mapping.landmark_target_vertex) flag[v] = 0;
  std::vector<int32_t> out;
  for (int32_t v = 0; v < nv; ++v)
    if (flag[v]) out.push_back(v);
  return out;
}

void fill_torn(std::vector<MatrixX3f>& fields, const std::vector<int32_t>& torn, const Csr& neighbors,
               int iterations) {
  if (torn.empty()) return;
  ref::parallel_for(static_cast<int64_t>(fields.size()), 1, [&](int64_t first, int64_t last) {
    std::vector<Eigen::RowVector3f> next(torn.size());
    for (int64_t f = first; f < last; ++f) {
      MatrixX3f& d = fields[static_cast<size_t>(f)];
      for (int it = 0; it < iterations; ++it) {
        for (size_t i = 0; i < torn.size(); ++i) {
          const int32_t v = torn[i];
          const int32_t begin = neighbors.offsets[v], end = neighbors.offsets[v + 1];
          if (begin == end) {
            next[i] = d.row(v);
            continue;
          }
          Eigen::RowVector3f sum = Eigen::RowVector3f::Zero();
          for (int32_t k = begin; k < end; ++k) sum += d.row(neighbors.items[k]);
          next[i] = sum / static_cast<float>(end - begin);
        }
        for (size_t i = 0; i < torn.size(); ++i) d.row(torn[i]) = next[i];
      }
    }
  });
}

}  // namespace facexfer::transfer
