// project, CPU reference: the plain loops against the AVX2 vector loops (cpu_reference/project.h,
// ProjectLoops), in the same run, on the problems build_mapping poses: ICT FaceKit onto itself,
// onto the far ICT person remeshed to ~40k vertices (face only, and face + scalp + neck), and
// onto Lee Perry-Smith. Checks first that both give the same bits.
//   ./bench/project_bench
#include <cstring>
#include <iostream>

#include "bench/bench_util.h"
#include "cpu_reference/parallel.h"
#include "cpu_reference/project.h"
#include "host/core/process_memory.h"
#include "host/eval/protocols.h"
#include "host/io/landmarks_json.h"
#include "host/io/rig.h"
#include "host/mapping/build_mapping.h"
#include "host/mapping/remesh.h"

using namespace facexfer;
namespace fs = std::filesystem;

namespace {

template <typename T>
T check(Result<T> r, const std::string& what) {
  if (!r.ok()) bench::die(what + ": " + r.status().message());
  return std::move(*r);
}

bool same_bits(const ref::ProjectResult& a, const ref::ProjectResult& b) {
  auto eq = [](const auto& x, const auto& y, size_t bytes) { return std::memcmp(x, y, bytes) == 0; };
  return a.triangle == b.triangle && a.bary.size() == b.bary.size() &&
         eq(a.bary.data(), b.bary.data(), sizeof(float) * size_t(a.bary.size())) &&
         eq(a.offset.data(), b.offset.data(), sizeof(float) * a.offset.size()) &&
         eq(a.distance.data(), b.distance.data(), sizeof(float) * a.distance.size());
}

}  // namespace

int main(int argc, char** argv) {
  tune_process_memory(argv);  // as the facexfer binary does
  if (argc > 1) {
    std::cout << "usage: project_bench (no options)\n";
    return std::strcmp(argv[1], "--help") ? 2 : 0;
  }
  const fs::path ict = bench::data_dir() / "ict-facekit";
  const Rig src = check(io::load_rig(ict), "ICT FaceKit");
  const Rig person = check(mapping::make_ict_person(ict, {3, -3, 3, -3, -3}), "person");
  struct Case {
    std::string name;
    Mesh mesh;
    Landmarks landmarks;
  };
  std::vector<Case> cases;
  cases.push_back({"ICT FaceKit onto itself", src.neutral, src.landmarks});
  for (bool uniform : {false, true}) {
    eval::EvalTarget t = check(eval::remeshed_person(person, 40000, uniform, 11), "remesh");
    cases.push_back({uniform ? "far person, ~40k, face + scalp + neck" : "far person, ~40k, face only", t.rig.neutral,
                     t.rig.landmarks});
  }
  {
    const Rig lps = check(io::load_rig(bench::data_dir() / "lee-perry-smith" / "LeePerrySmith.obj"), "Lee Perry-Smith");
    const Landmarks lm =
        check(io::read_landmarks_json("tests/data/landmarks/lee-perry-smith.landmarks.json", lps.neutral),
              "Lee Perry-Smith landmarks (run from the repository root)");
    cases.push_back({"Lee Perry-Smith", lps.neutral, lm});
  }
  std::cout << "# project, CPU reference: plain loops vs AVX2 vector loops (" << ref::reference_threads()
            << " threads; vector loops on this CPU: " << (ref::project_simd_loops_available() ? "yes" : "no, both plain")
            << ")\n\nOne projection of every target vertex (build_mapping's first pass), ms, median of runs; chunk "
               "boxes and corners built once beforehand.\n\n"
            << "| target | points | plain ms | vector ms | plain/vector |\n|---|---|---|---|---|\n";
  for (const Case& c : cases) {
    mapping::MappingOptions o;
    o.keep_detail = true;
    mapping::MappingReport report;
    check(mapping::build_mapping(src.neutral, src.landmarks, c.mesh, c.landmarks, o, nullptr, &report), c.name);
    ref::ProjectProblem pr = std::move(report.detail.problem);
    pr.chunks = ref::project_chunks(pr);
    ref::ProjectResult plain, fast;
    ref::project(pr, plain, ref::ProjectLoops::kPlain);
    ref::project(pr, fast, ref::ProjectLoops::kFastest);
    if (!same_bits(plain, fast)) bench::die(c.name + ": the vector loops differ from the plain ones");
    const double ms_plain = bench::median_ms([&] { ref::project(pr, plain, ref::ProjectLoops::kPlain); }, 5, 300);
    const double ms_fast = bench::median_ms([&] { ref::project(pr, fast, ref::ProjectLoops::kFastest); }, 5, 300);
    std::printf("| %s | %lld | %.1f | %.1f | %.2f |\n", c.name.c_str(), (long long)pr.points.rows(), ms_plain, ms_fast,
                ms_plain / ms_fast);
    std::fflush(stdout);
  }
  return 0;
}
