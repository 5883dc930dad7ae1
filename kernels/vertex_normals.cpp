#include "kernels/vertex_normals.h"

#include "host/mesh/adjacency.h"
#include "shaders/vertex_normals.spv.h"

namespace facexfer::kernels {

namespace {
struct Push {
  uint32_t num_vertices;
};
}  // namespace

Result<VertexNormals> VertexNormals::create(const vk::Device& device) {
  FX_ASSIGN_OR_RETURN(auto p, vk::ComputePipeline::create(
                                  device, {"vertex_normals", spirv::vertex_normals, 5, sizeof(Push), {kLocalSize}}));
  return VertexNormals(std::move(p));
}

Status VertexNormals::record(vk::Commands& commands, const Buffers& b, uint32_t num_vertices) const {
  return commands.dispatch(pipeline_, {b.positions, b.triangles, b.offsets, b.incident, b.normals},
                           Push{num_vertices}, vk::group_count(num_vertices, kLocalSize));
}

Result<MatrixX3f> vertex_normals(const vk::Device& device, const MatrixX3f& V, const MatrixX3i& F) {
  FX_ASSIGN_OR_RETURN(VertexNormals kernel, VertexNormals::create(device));
  const Csr inc = vertex_faces(F, V.rows());
  FX_ASSIGN_OR_RETURN(auto pos, device.create_buffer_from(std::span<const float>(V.data(), V.size())));
  FX_ASSIGN_OR_RETURN(auto tri, device.create_buffer_from(std::span<const int32_t>(F.data(), F.size())));
  FX_ASSIGN_OR_RETURN(auto off, device.create_buffer_from(std::span<const int32_t>(inc.offsets)));
  FX_ASSIGN_OR_RETURN(auto items, device.create_buffer_from(std::span<const int32_t>(inc.items)));
  FX_ASSIGN_OR_RETURN(auto nrm, device.create_buffer(V.size() * sizeof(float)));
  FX_ASSIGN_OR_RETURN(auto cmd, vk::Commands::create(device));
  FX_RETURN_IF_ERROR(cmd.begin());
  FX_RETURN_IF_ERROR(kernel.record(cmd, {&pos, &tri, &off, &items, &nrm}, static_cast<uint32_t>(V.rows())));
  FX_RETURN_IF_ERROR(cmd.submit_and_wait());
  MatrixX3f N(V.rows(), 3);
  FX_RETURN_IF_ERROR(device.read_into(nrm, std::span<float>(N.data(), N.size())));
  return N;
}

}  // namespace facexfer::kernels
