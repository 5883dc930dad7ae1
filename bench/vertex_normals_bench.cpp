// vertex_normals: GPU kernel vs CPU reference from ~2k to ~1.7M vertices (real meshes, midpoint
// subdivided). Checks the GPU result against the reference at every size before timing it.
//   ./bench/vertex_normals_bench [--device X] [--max-vertices N]
#include <cstring>
#include <iostream>

#include "bench/bench_util.h"
#include "cpu_reference/vertex_normals.h"
#include "host/core/context.h"
#include "host/io/obj.h"
#include "host/mesh/adjacency.h"
#include "host/mesh/subdivide.h"
#include "kernels/vertex_normals.h"

using namespace facexfer;

int main(int argc, char** argv) {
  std::string wanted;
  long max_vertices = 2'000'000;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--device") && i + 1 < argc) wanted = argv[++i];
    else if (!std::strcmp(argv[i], "--max-vertices") && i + 1 < argc) max_vertices = std::atol(argv[++i]);
    else {
      std::cout << "usage: vertex_normals_bench [--device X] [--max-vertices N]\n";
      return std::strcmp(argv[i], "--help") ? 2 : 0;
    }
  }
  auto ctx = vk::Context::create(wanted);
  if (!ctx.ok()) bench::die(ctx.status().message());
  const vk::Device& dev = *ctx->device;
  auto kernel = kernels::VertexNormals::create(dev);
  if (!kernel.ok()) bench::die(kernel.status().message());
  auto cmd = vk::Commands::create(dev);
  auto ts = vk::TimestampPool::create(dev, 2);
  std::cout << "# vertex_normals, device: " << dev.info().name << "\n\n"
            << "| mesh | vertices | triangles | CPU ref ms | GPU kernel ms | GPU end-to-end ms | CPU/GPU kernel | CPU/GPU e2e | max err |\n"
            << "|---|---|---|---|---|---|---|---|---|\n";
  struct Case { std::string file; int levels; };
  std::vector<Case> cases = {{"mediapipe/canonical_face_model.obj", 1}, {"ict-facekit/generic_neutral_mesh.obj", 0},
                             {"ict-facekit/generic_neutral_mesh.obj", 1}, {"ict-facekit/generic_neutral_mesh.obj", 2},
                             {"ict-facekit/generic_neutral_mesh.obj", 3}};
  for (const auto& c : cases) {
    auto base = io::read_obj(bench::data_dir() / c.file);
    if (!base.ok()) bench::die(base.status().message());
    Mesh m = *base;
    for (int l = 0; l < c.levels; ++l) m = subdivide_midpoint(m);
    if (m.num_vertices() > max_vertices) continue;
    // Check first.
    MatrixX3f ref = ref::vertex_normals(m.V, m.F);
    auto gpu = kernels::vertex_normals(dev, m.V, m.F);
    if (!gpu.ok()) bench::die(gpu.status().message());
    double err = (*gpu - ref).cwiseAbs().maxCoeff();
    if (err > 1e-4) bench::die("GPU result differs from the reference by " + std::to_string(err));
    // Time: CPU reference; GPU kernel alone (timestamps, buffers resident); GPU end to end.
    double cpu_ms = bench::median_ms([&] { ref = ref::vertex_normals(m.V, m.F); });
    const Csr inc = vertex_faces(m.F, m.V.rows());
    auto pos = dev.create_buffer_from(std::span<const float>(m.V.data(), m.V.size()));
    auto tri = dev.create_buffer_from(std::span<const int32_t>(m.F.data(), m.F.size()));
    auto off = dev.create_buffer_from(std::span<const int32_t>(inc.offsets));
    auto items = dev.create_buffer_from(std::span<const int32_t>(inc.items));
    auto nrm = dev.create_buffer(m.V.size() * 4);
    double kernel_ms = -1;
    if (ts.ok()) {
      std::vector<double> samples;
      for (int r = 0; r < 5; ++r) {
        (void)cmd->begin();
        cmd->reset_timestamps(*ts);
        cmd->timestamp(*ts, 0);
        (void)kernel->record(*cmd, {&*pos, &*tri, &*off, &*items, &*nrm}, static_cast<uint32_t>(m.V.rows()));
        cmd->timestamp(*ts, 1);
        (void)cmd->submit_and_wait();
        samples.push_back((*ts->read_intervals_ms())[0]);
      }
      std::sort(samples.begin(), samples.end());
      kernel_ms = samples[2];
    }
    double e2e_ms = bench::median_ms([&] { (void)kernels::vertex_normals(dev, m.V, m.F); });
    std::printf("| %s x%d | %ld | %ld | %.2f | %.3f | %.2f | %.1f | %.2f | %.1e |\n", c.file.c_str(), c.levels,
                (long)m.num_vertices(), (long)m.num_faces(), cpu_ms, kernel_ms, e2e_ms, cpu_ms / kernel_ms,
                cpu_ms / e2e_ms, err);
    std::fflush(stdout);
  }
  std::printf("\npeak RSS: %.0f MiB\n", bench::peak_rss_mib());
  return 0;
}
