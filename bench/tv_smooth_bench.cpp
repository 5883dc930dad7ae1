// tv_smooth, CPU reference: one iteration of the plain loops against the AVX-512 blocks
// (cpu_reference/tv_smooth.h, TvLoops), on real meshes with 1 to 57 fields (ICT FaceKit's own
// shapes), in the same run. Checks first that both give the same bits after three iterations.
//   ./bench/tv_smooth_bench [--fields a,b,c]
#include <cstring>
#include <iostream>
#include <sstream>

#include "bench/bench_util.h"
#include "cpu_reference/tv_smooth.h"
#include "host/io/obj.h"
#include "cpu_reference/parallel.h"
#include "host/io/rig.h"

using namespace facexfer;

int main(int argc, char** argv) {
  std::vector<size_t> counts = {1, 3, 16, 57};
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--fields") && i + 1 < argc) {
      counts.clear();
      std::stringstream ss(argv[++i]);
      for (std::string t; std::getline(ss, t, ',');) counts.push_back(std::stoul(t));
    } else {
      std::cout << "usage: tv_smooth_bench [--fields a,b,c]\n";
      return std::strcmp(argv[i], "--help") ? 2 : 0;
    }
  }
  auto rig = io::load_rig(bench::data_dir() / "ict-facekit");
  if (!rig.ok()) bench::die(rig.status().message());
  std::cout << "# tv_smooth CPU reference: plain loops vs AVX-512 blocks (" << ref::reference_threads()
            << " threads; blocked loops on this CPU: " << (ref::tv_blocked_loops_available() ? "yes" : "no, both plain")
            << ")\n\nOne iteration (levels 2), ms, median of runs; fields: ICT FaceKit's shapes in its order.\n\n"
            << "| mesh | vertices | fields | plain ms | blocked ms | plain/blocked |\n|---|---|---|---|---|---|\n";
  const Mesh& mesh = rig->neutral;
  const ref::TvSmoothOptions o;
  const ref::TvNeighbours nbrs = ref::tv_neighbours(mesh.F, mesh.num_vertices(), o);
  const std::vector<uint8_t> fixed(static_cast<size_t>(mesh.num_vertices()), 0);
  for (size_t count : counts) {
    std::vector<MatrixX3f> fields;
    for (size_t k = 0; k < count; ++k) fields.push_back(rig->deltas[k % rig->deltas.size()]);
    const auto params = ref::tv_field_params(fields, o);
    const std::vector<float> d0 = ref::pack_fields(fields);
    // Check: three iterations each way, bit for bit.
    std::vector<float> a = d0, b = d0, scratch;
    for (int k = 0; k < 3; ++k) {
      ref::tv_iterate_packed(nbrs, fixed, params, d0, a, scratch, ref::TvLoops::kPlain);
      std::swap(a, scratch);
      ref::tv_iterate_packed(nbrs, fixed, params, d0, b, scratch, ref::TvLoops::kFastest);
      std::swap(b, scratch);
    }
    if (a.size() != b.size() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) != 0)
      bench::die("the blocked loops differ from the plain ones at " + std::to_string(count) + " fields");
    std::vector<float> out;
    const double plain = bench::median_ms(
        [&] { ref::tv_iterate_packed(nbrs, fixed, params, d0, a, out, ref::TvLoops::kPlain); }, 5, 300);
    const double blocked = bench::median_ms(
        [&] { ref::tv_iterate_packed(nbrs, fixed, params, d0, a, out, ref::TvLoops::kFastest); }, 5, 300);
    std::printf("| ICT FaceKit | %lld | %zu | %.2f | %.2f | %.2f |\n", (long long)mesh.num_vertices(), count, plain,
                blocked, plain / blocked);
  }
  return 0;
}
