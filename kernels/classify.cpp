#include "kernels/classify.h"

#include "shaders/classify.spv.h"

namespace facexfer::kernels {

namespace {
struct Push {
  uint32_t num_points;
  uint32_t num_triangles;
  float min_z;
};
}  // namespace

Result<Classify> Classify::create(const vk::Device& device) {
  FX_ASSIGN_OR_RETURN(auto p, vk::ComputePipeline::create(
                                  device, {"classify", spirv::classify, 5, sizeof(Push), {kLocalSize}}));
  return Classify(std::move(p));
}

Status Classify::record(vk::Commands& commands, const Buffers& b, uint32_t num_points, uint32_t num_triangles,
                        float min_z) const {
  return commands.dispatch(pipeline_, {b.points, b.corners, b.triangles, b.labels, b.bary},
                           Push{num_points, num_triangles, min_z}, vk::group_count(num_points, kLocalSize));
}

Status classify(const vk::Device& device, const MatrixX3f& points, float min_z, const MatrixX2f& corners,
                const MatrixX3i& triangles, std::vector<int32_t>& label, MatrixX3f& bary) {
  FX_ASSIGN_OR_RETURN(Classify kernel, Classify::create(device));
  const auto n = static_cast<size_t>(points.rows());
  FX_ASSIGN_OR_RETURN(auto pts, device.create_buffer_from(std::span<const float>(points.data(), points.size())));
  FX_ASSIGN_OR_RETURN(auto cor, device.create_buffer_from(std::span<const float>(corners.data(), corners.size())));
  FX_ASSIGN_OR_RETURN(auto tri,
                      device.create_buffer_from(std::span<const int32_t>(triangles.data(), triangles.size())));
  FX_ASSIGN_OR_RETURN(auto lab, device.create_buffer(n * sizeof(int32_t)));
  FX_ASSIGN_OR_RETURN(auto bar, device.create_buffer(n * 3 * sizeof(float)));
  FX_ASSIGN_OR_RETURN(auto cmd, vk::Commands::create(device));
  FX_RETURN_IF_ERROR(cmd.begin());
  FX_RETURN_IF_ERROR(kernel.record(cmd, {&pts, &cor, &tri, &lab, &bar}, static_cast<uint32_t>(n),
                                   static_cast<uint32_t>(triangles.rows()), min_z));
  FX_RETURN_IF_ERROR(cmd.submit_and_wait());
  label.resize(n);
  bary.resize(static_cast<Eigen::Index>(n), 3);
  FX_RETURN_IF_ERROR(device.read_into(lab, std::span<int32_t>(label)));
  FX_RETURN_IF_ERROR(device.read_into(bar, std::span<float>(bary.data(), bary.size())));
  return ok_status();
}

}  // namespace facexfer::kernels
