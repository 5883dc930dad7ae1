// The evaluation protocols (host/eval/protocols.h) end to end with their wall times: the same
// library calls as `facexfer evaluate --protocol all`, in a program that does not need the CLI's
// other stages (the video stage's OpenCV/dlib), so it builds quickly on a loaded machine.
//   ./bench/evaluate_bench [--cpu] [--quick] [--export DIR] [--peer DIR] [--json OUT] [--markdown OUT]
//                          [--protocols double,groundtruth,jeeliz,openings]
// Run from the repository root (landmark sidecars: tests/data/landmarks).
#include <chrono>
#include <cstring>
#include <iostream>

#include "bench/bench_util.h"
#include "host/core/process_memory.h"
#include "host/core/context.h"
#include "host/eval/protocols.h"
#include "host/core/file_util.h"

using namespace facexfer;

int main(int argc, char** argv) {
  tune_process_memory(argv);  // as the facexfer binary does
  eval::EvalOptions o;
  o.data_dir = bench::data_dir();
  o.ict_folder = o.data_dir / "ict-facekit";
  o.landmarks_dir = "tests/data/landmarks";
  bool cpu = false;
  std::string json_out, md_out, protocols = "double,groundtruth,jeeliz,openings";
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--cpu")) cpu = true;
    else if (!std::strcmp(argv[i], "--quick")) o.quick = true;
    else if (!std::strcmp(argv[i], "--export") && i + 1 < argc) o.export_dir = argv[++i];
    else if (!std::strcmp(argv[i], "--peer") && i + 1 < argc) o.peer_dir = argv[++i];
    else if (!std::strcmp(argv[i], "--json") && i + 1 < argc) json_out = argv[++i];
    else if (!std::strcmp(argv[i], "--markdown") && i + 1 < argc) md_out = argv[++i];
    else if (!std::strcmp(argv[i], "--protocols") && i + 1 < argc) protocols = argv[++i];
    else {
      std::cout << "usage: evaluate_bench [--cpu] [--quick] [--export DIR] [--peer DIR] [--json OUT] [--markdown OUT]\n"
                   "                      [--protocols double,groundtruth,jeeliz,openings]\n";
      return std::strcmp(argv[i], "--help") ? 2 : 0;
    }
  }
  std::unique_ptr<vk::Context> ctx;
  if (!cpu) {
    auto c = vk::Context::create("");
    if (!c.ok()) bench::die(c.status().message());
    ctx = std::make_unique<vk::Context>(std::move(c).value());
    o.device = ctx->device.get();
  }
  o.log = [](const std::string& s) { std::cerr << s << "\n"; };
  eval::EvalInputs in(o);
  std::string md, js = "[";
  const auto t0 = std::chrono::steady_clock::now();
  auto emit = [&](const std::string& m, const std::string& j) {
    std::cout << m << "\n" << std::flush;
    md += m + "\n";
    js += (js.size() > 1 ? ",\n" : "") + j;
  };
  auto want = [&](const char* p) { return protocols.find(p) != std::string::npos; };
  if (want("double")) {
    auto r = eval::run_double_transfer(in);
    if (!r.ok()) bench::die(r.status().message());
    emit(eval::to_markdown(*r), eval::to_json(*r));
  }
  if (want("groundtruth")) {
    auto r = eval::run_groundtruth(in);
    if (!r.ok()) bench::die(r.status().message());
    emit(eval::to_markdown(*r), eval::to_json(*r));
  }
  if (want("jeeliz")) {
    auto r = eval::run_jeeliz(in);
    if (!r.ok()) std::cout << "## Jeeliz boy\n\nnot run: " << r.status().message() << "\n\n";
    else emit(eval::to_markdown(*r), eval::to_json(*r));
  }
  if (want("openings")) {
    auto r = eval::run_openings(in);
    if (!r.ok()) bench::die(r.status().message());
    emit(eval::to_markdown(*r), eval::to_json(*r));
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "All protocols: " << s << " s wall, peak RSS " << bench::peak_rss_mib() << " MiB, device "
            << (o.device ? o.device->info().name : "CPU reference") << ".\n";
  js += "]\n";
  if (!json_out.empty() && !io::write_file_atomically(json_out, js).ok()) bench::die("cannot write " + json_out);
  if (!md_out.empty() && !io::write_file_atomically(md_out, md).ok()) bench::die("cannot write " + md_out);
  return 0;
}
