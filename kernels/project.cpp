#include "kernels/project.h"

#include "shaders/project.spv.h"

namespace facexfer::kernels {

namespace {
struct Push {
  uint32_t num_points;
  float cos2;
  float tie_tolerance;
  float detour_factor2;
  float detour_add2;
  uint32_t num_lists;
  uint32_t num_chunks;
};

template <typename Matrix>
auto span_of(const Matrix& m) {
  return std::span<const typename Matrix::Scalar>(m.data(), static_cast<size_t>(m.size()));
}
}  // namespace

Result<Project> Project::create(const vk::Device& device) {
  FX_ASSIGN_OR_RETURN(auto p, vk::ComputePipeline::create(
                                  device, {"project", spirv::project, 14, sizeof(Push), {kLocalSize}}));
  return Project(std::move(p));
}

Status Project::record(vk::Commands& commands, const Buffers& b, uint32_t num_points, const ref::ProjectProblem& pr,
                       const ref::ProjectChunks& chunks) const {
  const auto num_lists = static_cast<uint32_t>(chunks.base.size() - 1);
  const auto num_chunks = static_cast<uint32_t>(chunks.base.back());
  return commands.dispatch(pipeline_,
                           {b.points, b.normals, b.lists, b.maps, b.list_offsets, b.list_items, b.source_v, b.source_f,
                            b.source_n, b.out_triangle, b.out_floats, b.blend, b.chunk_base, b.chunk_boxes},
                           Push{num_points, pr.cos2, pr.tie_tolerance, pr.detour_factor2, pr.detour_add2, num_lists,
                                num_chunks},
                           vk::group_count(num_points, kLocalSize));
}

Status project(const vk::Device& device, const ref::ProjectProblem& pr, ref::ProjectResult& out) {
  FX_ASSIGN_OR_RETURN(Project kernel, Project::create(device));
  const auto n = static_cast<size_t>(pr.points.rows());
  FX_ASSIGN_OR_RETURN(auto points, device.create_buffer_from(span_of(pr.points)));
  FX_ASSIGN_OR_RETURN(auto normals, device.create_buffer_from(span_of(pr.normals)));
  std::vector<int32_t> packed(3 * n);
  for (size_t i = 0; i < n; ++i) {
    packed[3 * i] = pr.list[i];
    packed[3 * i + 1] = pr.near_map[i];
    packed[3 * i + 2] = pr.far_map[i];
  }
  FX_ASSIGN_OR_RETURN(auto lists, device.create_buffer_from(std::span<const int32_t>(packed)));
  FX_ASSIGN_OR_RETURN(auto blend, device.create_buffer_from(std::span<const float>(pr.blend)));
  FX_ASSIGN_OR_RETURN(auto maps, device.create_buffer_from(std::span<const float>(pr.maps)));
  FX_ASSIGN_OR_RETURN(auto offsets, device.create_buffer_from(std::span<const int32_t>(pr.candidates.offsets)));
  FX_ASSIGN_OR_RETURN(auto items, device.create_buffer_from(std::span<const int32_t>(pr.candidates.items)));
  FX_ASSIGN_OR_RETURN(auto sv, device.create_buffer_from(span_of(pr.source_V)));
  FX_ASSIGN_OR_RETURN(auto sf, device.create_buffer_from(span_of(pr.source_F)));
  FX_ASSIGN_OR_RETURN(auto sn, device.create_buffer_from(span_of(pr.source_normals)));
  const ref::ProjectChunks built = pr.chunks.base.empty() ? ref::project_chunks(pr, /*with_corners=*/false) : ref::ProjectChunks{};
  const ref::ProjectChunks& chunks = pr.chunks.base.empty() ? built : pr.chunks;
  // Chunks and groups share two buffers (shaders/project.comp): bases, then boxes. A problem
  // without candidates has no box: one dummy box keeps the buffer non-empty.
  std::vector<int32_t> bases = chunks.base;
  bases.insert(bases.end(), chunks.group_base.begin(), chunks.group_base.end());
  std::vector<float> boxes = chunks.boxes;
  boxes.insert(boxes.end(), chunks.group_boxes.begin(), chunks.group_boxes.end());
  if (boxes.empty()) boxes.assign(6, 0.0f);
  FX_ASSIGN_OR_RETURN(auto chunk_base, device.create_buffer_from(std::span<const int32_t>(bases)));
  FX_ASSIGN_OR_RETURN(auto chunk_boxes, device.create_buffer_from(std::span<const float>(boxes)));
  FX_ASSIGN_OR_RETURN(auto tri, device.create_buffer(n * sizeof(int32_t)));
  FX_ASSIGN_OR_RETURN(auto floats, device.create_buffer(n * 5 * sizeof(float)));
  FX_ASSIGN_OR_RETURN(auto cmd, vk::Commands::create(device));
  FX_RETURN_IF_ERROR(cmd.begin());
  FX_RETURN_IF_ERROR(kernel.record(cmd, {&points, &normals, &lists, &maps, &offsets, &items, &sv, &sf, &sn, &tri, &floats, &blend,
                                    &chunk_base, &chunk_boxes},
                                   static_cast<uint32_t>(n), pr, chunks));
  FX_RETURN_IF_ERROR(cmd.submit_and_wait());
  out.triangle.resize(n);
  FX_RETURN_IF_ERROR(device.read_into(tri, std::span<int32_t>(out.triangle)));
  std::vector<float> f(n * 5);
  FX_RETURN_IF_ERROR(device.read_into(floats, std::span<float>(f)));
  out.bary.resize(static_cast<Eigen::Index>(n), 3);
  out.offset.resize(n);
  out.distance.resize(n);
  for (size_t i = 0; i < n; ++i) {
    out.bary.row(static_cast<Eigen::Index>(i)) << f[5 * i], f[5 * i + 1], f[5 * i + 2];
    out.offset[i] = f[5 * i + 3];
    out.distance[i] = f[5 * i + 4];
  }
  return ok_status();
}

}  // namespace facexfer::kernels
