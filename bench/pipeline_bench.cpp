// The whole pipeline, stage by stage (issue 4 item 6): mapping (its steps: classify, KNN relabel,
// project, ...), transfer and smoothing, GPU path and CPU reference in the same run, on a
// remeshed ICT person (~2k vertices, midpoint-subdivided up to ~1M) and on real meshes; per-stage
// milliseconds, CPU/GPU ratio, peak memory, the growth exponent, beside the paper's Table II.
// Then the headline: mapping + all 57 expressions + smoothing onto a ~40k-vertex target, beside
// Blender's Surface Deform (bind + 57 shapes) on the same target when --peer is given.
// Every result is checked (GPU against CPU reference, the transfer of jawOpen is sane) before
// its time is reported.
//   ./bench/pipeline_bench [--device X] [--max-vertices N] [--cpu-max-vertices N] [--no-headline]
//                          [--no-scaling] [--peer] [--peer-out DIR] [--peer-script PATH]
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "bench/bench_util.h"
#include "cpu_reference/parallel.h"
#include "host/core/context.h"
#include "host/eval/metrics.h"
#include "host/eval/protocols.h"
#include "host/core/file_util.h"
#include "host/core/process_memory.h"
#include "host/io/landmarks_json.h"
#include "host/io/obj.h"
#include "host/io/rig.h"
#include "host/mapping/build_mapping.h"
#include "host/mapping/remesh.h"
#include "host/mesh/subdivide.h"
#include "host/transfer/quality.h"
#include "host/transfer/transfer_rig.h"

using namespace facexfer;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

template <typename T>
T check(Result<T> r, const std::string& what) {
  if (!r.ok()) bench::die(what + ": " + r.status().message());
  return std::move(r).value();
}

double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

struct Run {  // one device's figures on one target
  std::map<std::string, double> ms;  // stage -> ms
  double total_ms = 0;
  Mapping mapping;
  MatrixX3f field, smoothed;
};

// Mapping, transfer (no smoothing) and smoothing of one expression, timed stage by stage.
Run run_stages(const Rig& src, const Mesh& target, const Landmarks& target_lm, const MatrixX3f& field,
               const vk::Device* device) {
  Run r;
  mapping::MappingReport rep;
  r.mapping = check(mapping::build_mapping(src.neutral, src.landmarks, target, target_lm, {}, device, &rep), "mapping");
  double steps = 0;
  for (const mapping::StepTime& s : rep.steps) {
    r.ms["map: " + s.name] += s.ms;
    steps += s.ms;
  }
  transfer::TransferOptions raw;
  raw.smooth = false;
  raw.quality = false;
  auto t0 = Clock::now();
  auto a = check(transfer::transfer_fields(src.neutral, src.landmarks, target, r.mapping, {field}, raw, device), "transfer");
  r.ms["transfer"] = ms_since(t0);
  transfer::TransferOptions sm;
  sm.smooth = true;  // off by default (host/transfer/transfer_rig.h); timed here as its own stage
  sm.quality = false;
  t0 = Clock::now();
  auto b = check(transfer::transfer_fields(src.neutral, src.landmarks, target, r.mapping, {field}, sm, device), "smoothing");
  // The smoothing stage alone: the second call's time minus its own transfer.
  r.ms["smoothing"] = b.smooth_ms;
  r.field = a.fields[0];
  r.smoothed = b.fields[0];
  r.total_ms = rep.total_ms + r.ms["transfer"] + r.ms["smoothing"];
  (void)steps;
  return r;
}

// GPU against CPU reference: mapping labels and triangles (counts that differ), fields (max error
// relative to the largest displacement). Dies beyond the stated tolerances.
void check_parity(const Run& g, const Run& c, const std::string& what) {
  int64_t region = 0, tri = 0;
  for (size_t i = 0; i < g.mapping.region.size(); ++i) {
    region += g.mapping.region[i] != c.mapping.region[i];
    tri += g.mapping.source_triangle[i] != c.mapping.source_triangle[i];
  }
  const double n = double(g.mapping.region.size());
  const double scale = std::max(1e-12, double(c.smoothed.rowwise().norm().maxCoeff()));
  const double e_raw = (g.field - c.field).rowwise().norm().maxCoeff() / scale;
  const double e_sm = (g.smoothed - c.smoothed).rowwise().norm().maxCoeff() / scale;
  std::printf("  parity %s: regions differ at %lld, source triangles at %lld of %.0f; transfer max err %.2e, "
              "smoothed %.2e (of the largest displacement)\n",
              what.c_str(), (long long)region, (long long)tri, n, e_raw, e_sm);
  // Ties between nearly equidistant triangles may resolve differently in float: allow 0.1 % of
  // the points, and field errors of 1e-3 (transfer) / 1e-2 (20 smoothing iterations) relative.
  if (region > n * 1e-3 || tri > n * 1e-3) bench::die("GPU and CPU mappings differ on " + what);
  if (e_raw > 1e-3 || e_sm > 1e-2) bench::die("GPU and CPU fields differ on " + what);
}

// The transfer of jawOpen is sane: the chin landmark (8) moves by about the source's motion
// scaled by the face size, in the same direction after the canonical alignment.
void check_sane(const Rig& src, const MatrixX3f& src_field, const Mesh& target, const Landmarks& tlm,
                const MatrixX3f& field, const std::string& what) {
  auto chin = [](const Mesh& m, const Landmarks& lm, const MatrixX3f& f) {
    const SurfacePoint& p = lm.points[8];
    if (p.triangle < 0) return Eigen::Vector3f(f.row(p.vertex).transpose());
    Eigen::Vector3f d = Eigen::Vector3f::Zero();
    for (int k = 0; k < 3; ++k) d += p.bary[k] * f.row(m.F(p.triangle, k)).transpose();
    return d;
  };
  const Eigen::Vector3f ds = chin(src.neutral, src.landmarks, src_field), dt = chin(target, tlm, field);
  const double scale = transfer::face_scale(src.neutral, src.landmarks, target, tlm);
  const double ratio = dt.norm() / (ds.norm() * scale);
  const double cosang = ds.dot(dt) / (ds.norm() * dt.norm() + 1e-30);
  if (!(ratio > 0.5 && ratio < 2 && cosang > 0.8))
    bench::die(what + ": jawOpen transfer not sane (chin motion ratio " + std::to_string(ratio) + ", cos " +
               std::to_string(cosang) + ")");
}

double fit_exponent(const std::vector<std::pair<double, double>>& pts) {  // log t = a + k log n
  if (pts.size() < 2) return NAN;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (auto [n, t] : pts) {
    const double x = std::log(n), y = std::log(t);
    sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  const double m = double(pts.size());
  return (m * sxy - sx * sy) / (m * sxx - sx * sx);
}

struct Target {
  std::string name;
  Mesh mesh;
  Landmarks lm;
};

}  // namespace

int main(int argc, char** argv) {
  tune_process_memory(argv);  // as the facexfer binary does
  std::string wanted;
  long max_vertices = 1'200'000, cpu_max = 1'200'000;
  bool headline = true, scaling = true, peer = false;
  fs::path peer_out = "/tmp/facexfer-peer-headline", peer_script = "bench/peer/run_peer.sh";
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--device") && i + 1 < argc) wanted = argv[++i];
    else if (!std::strcmp(argv[i], "--max-vertices") && i + 1 < argc) max_vertices = std::atol(argv[++i]);
    else if (!std::strcmp(argv[i], "--cpu-max-vertices") && i + 1 < argc) cpu_max = std::atol(argv[++i]);
    else if (!std::strcmp(argv[i], "--no-headline")) headline = false;
    else if (!std::strcmp(argv[i], "--no-scaling")) scaling = false;
    else if (!std::strcmp(argv[i], "--peer")) peer = true;
    else if (!std::strcmp(argv[i], "--peer-out") && i + 1 < argc) peer_out = argv[++i];
    else if (!std::strcmp(argv[i], "--peer-script") && i + 1 < argc) peer_script = argv[++i];
    else {
      std::cout << "usage: pipeline_bench [--device X] [--max-vertices N] [--cpu-max-vertices N] [--no-headline]\n"
                   "                      [--no-scaling] [--peer] [--peer-out DIR] [--peer-script PATH]\n"
                   "  --cpu-max-vertices N  run the CPU reference only up to N target vertices (it is slow)\n"
                   "  --peer                also run Blender Surface Deform (bench/peer/run_peer.sh) on the\n"
                   "                        headline target; needs Blender (bench/peer/install_blender.sh); run from\n"
                   "                        the repository root or give --peer-script bench/peer/run_peer.sh\n";
      return std::strcmp(argv[i], "--help") ? 2 : 0;
    }
  }
  auto ctx = vk::Context::create(wanted);
  if (!ctx.ok()) bench::die(ctx.status().message());
  const vk::Device& dev = *ctx->device;
  const auto& info = dev.info();
  std::printf("# pipeline bench\n\nGPU path: %s (subgroup %u, max storage buffer %.0f MiB, max workgroups x %u); "
              "CPU reference: the same machine's CPU, %d threads (project, transfer and smoothing; "
              "cpu_reference/parallel.h). %u hardware threads.\n\n",
              info.name.c_str(), info.subgroup_size, info.max_storage_buffer_range / 1048576.0,
              info.max_workgroup_count_x, ref::reference_threads(), std::thread::hardware_concurrency());

  const fs::path ict = bench::data_dir() / "ict-facekit";
  const Rig src = check(io::load_rig(ict), "ICT FaceKit");
  const size_t jaw = size_t(std::find(src.names.begin(), src.names.end(), "jawOpen") - src.names.begin());
  if (jaw >= src.names.size()) bench::die("ICT FaceKit has no jawOpen");
  const Rig person = check(mapping::make_ict_person(ict, {3, -3, 3, -3, -3}), "person");

  if (scaling) {
    std::vector<Target> targets;
    {
      eval::EvalTarget base = check(eval::remeshed_person(person, 2000, true, 3), "remesh");
      const MatrixX3f lm_pos = landmark_positions(base.rig.neutral, base.rig.landmarks);
      Mesh m = base.rig.neutral;
      for (int level = 0; level <= 4 && m.num_vertices() <= max_vertices; ++level) {
        targets.push_back({"person (remeshed, uniform)" + (level ? " x" + std::to_string(level) + " subdivided" : ""), m,
                           mapping::landmarks_at(m, lm_pos)});
        m = subdivide_midpoint(m);
      }
      targets.push_back({"ict-facekit (itself)", src.neutral, src.landmarks});
      // The 2k series jumps from 489k to 1.9M; a ~4k remesh subdivided four times lands at ~1M,
      // the top of the range.
      if (max_vertices >= 1'000'000) {
        eval::EvalTarget base4 = check(eval::remeshed_person(person, 4100, true, 3), "remesh");
        const MatrixX3f lm4 = landmark_positions(base4.rig.neutral, base4.rig.landmarks);
        Mesh m4 = base4.rig.neutral;
        for (int level = 0; level < 4; ++level) m4 = subdivide_midpoint(m4);
        if (m4.num_vertices() <= max_vertices)
          targets.push_back({"person (remeshed ~4k, uniform) x4 subdivided", m4, mapping::landmarks_at(m4, lm4)});
      }
    }
    std::sort(targets.begin(), targets.end(),
              [](const Target& a, const Target& b) { return a.mesh.num_vertices() < b.mesh.num_vertices(); });
    std::printf("## Stages, one expression (jawOpen), source ICT FaceKit (26,719 vertices)\n\n"
                "| target | vertices | stage | GPU ms | CPU ms | CPU/GPU |\n|---|---|---|---|---|---|\n");
    std::vector<std::pair<double, double>> gpu_pts, cpu_pts, gpu_big, cpu_big;
    std::string summary;
    for (const Target& t : targets) {
      const int64_t n = t.mesh.num_vertices();
      std::fprintf(stderr, "[bench] %s: %lld vertices\n", t.name.c_str(), (long long)n);
      const Run g = run_stages(src, t.mesh, t.lm, src.deltas[jaw], &dev);
      check_sane(src, src.deltas[jaw], t.mesh, t.lm, g.smoothed, t.name);
      Run c;
      const bool with_cpu = n <= cpu_max;
      if (with_cpu) {
        c = run_stages(src, t.mesh, t.lm, src.deltas[jaw], nullptr);
        check_parity(g, c, t.name);
      }
      // A figure with a fixed number of decimals, or the text for a stage the CPU did not run.
      auto fixed = [&](double v, int decimals, const char* missing) {
        char b[64];
        std::snprintf(b, sizeof b, "%.*f", decimals, v);
        return with_cpu ? std::string(b) : std::string(missing);
      };
      for (const auto& [stage, ms] : g.ms) {
        const double cms = with_cpu ? c.ms.at(stage) : NAN;
        std::printf("| %s | %lld | %s | %.1f | %s | %s |\n", t.name.c_str(), (long long)n, stage.c_str(), ms,
                    fixed(cms, 1, "not run").c_str(), fixed(cms / ms, 2, "-").c_str());
      }
      std::printf("| %s | %lld | **total** | **%.1f** | **%s** | **%s** |\n", t.name.c_str(), (long long)n, g.total_ms,
                  fixed(c.total_ms, 1, "not run").c_str(), fixed(c.total_ms / g.total_ms, 2, "-").c_str());
      char line[256];
      std::snprintf(line, sizeof line, "| %s | %lld | %.3f | %s | %s | %.0f |\n", t.name.c_str(), (long long)n,
                    g.total_ms / 1000, fixed(c.total_ms / 1000, 3, "not run").c_str(),
                    fixed(c.total_ms / g.total_ms, 2, "-").c_str(), bench::peak_rss_mib());
      summary += line;
      gpu_pts.push_back({double(n), g.total_ms});
      if (n >= 28000) gpu_big.push_back({double(n), g.total_ms});
      if (with_cpu) {
        cpu_pts.push_back({double(n), c.total_ms});
        if (n >= 28000) cpu_big.push_back({double(n), c.total_ms});
      }
      std::fflush(stdout);
    }
    std::printf("\n## Totals (mapping + transfer + smoothing of one expression), beside the paper's Table II\n\n"
                "| target | vertices | GPU s | CPU s | CPU/GPU | peak RSS so far MiB |\n|---|---|---|---|---|---|\n%s",
                summary.c_str());
    std::printf("\nThe paper (Table II, Xeon E5-1620 v3, one expression): 958 s Seq3 (28,887 v), 655 s Mocap (2,494 v), "
                "720 s Ogre (19,985 v), 1,188 s Face (28,332 v).\n\n");
    std::printf("Growth, time ~ n^k (least squares on log-log): GPU k = %.2f over all sizes, %.2f from 28k up; "
                "CPU k = %.2f over all sizes, %.2f from 28k up.\n\n",
                fit_exponent(gpu_pts), fit_exponent(gpu_big), fit_exponent(cpu_pts), fit_exponent(cpu_big));
  }

  if (headline) {
    std::fprintf(stderr, "[bench] headline: remeshing the person to ~40k vertices\n");
    eval::EvalTarget t = check(eval::remeshed_person(person, 40000, true, 11), "remesh");
    Rig target;
    target.neutral = t.rig.neutral;
    target.landmarks = t.rig.landmarks;
    const int64_t n = target.neutral.num_vertices();
    // All 57 shapes, quality report on (what a user gets), and smoothing on although it is off by
    // default: the speed target counts it.
    transfer::TransferOptions opt;
    opt.smooth = true;
    std::printf("## Headline: mapping + all %zu expressions + smoothing onto a %lld-vertex target\n\n",
                src.num_shapes(), (long long)n);
    std::printf("| path | mapping s | transfer s | smoothing s | quality s | total s |\n|---|---|---|---|---|---|\n");
    double gpu_total = 0, cpu_total = 0, gpu_unsmoothed = 0, cpu_unsmoothed = 0;
    std::vector<MatrixX3f> gpu_deltas;
    for (int pass = 0; pass < 2; ++pass) {
      const vk::Device* d = pass == 0 ? &dev : nullptr;
      std::fprintf(stderr, "[bench] headline on %s\n", d ? info.name.c_str() : "the CPU reference");
      const auto t0 = Clock::now();
      transfer::TransferResult r = check(transfer::transfer_rig(src, target, opt, d), "headline transfer");
      const double total = ms_since(t0) / 1000;
      // The default path (no smoothing): the same run without the smoothing stage's time.
      (pass == 0 ? gpu_unsmoothed : cpu_unsmoothed) = total - r.timings.smooth_ms / 1000;
      if (pass == 0) {
        gpu_total = total;
        gpu_deltas = r.rig.deltas;
        check_sane(src, src.deltas[jaw], target.neutral, target.landmarks, r.rig.deltas[jaw], "headline");
      } else {
        cpu_total = total;
        double worst = 0;
        for (size_t k = 0; k < gpu_deltas.size(); ++k) {
          const double s = std::max(1e-12, double(r.rig.deltas[k].rowwise().norm().maxCoeff()));
          worst = std::max(worst, double((gpu_deltas[k] - r.rig.deltas[k]).rowwise().norm().maxCoeff()) / s);
        }
        std::printf("| parity | GPU vs CPU, all shapes: max error %.2e of each shape's largest displacement | | | | |\n",
                    worst);
        if (worst > 1e-2) bench::die("headline: GPU and CPU shapes differ");
      }
      std::printf("| %s | %.2f | %.2f | %.2f | %.2f | **%.2f** |\n", d ? info.name.c_str() : "CPU reference",
                  r.timings.mapping_ms / 1000, r.timings.transfer_ms / 1000, r.timings.smooth_ms / 1000,
                  r.timings.quality_ms / 1000, total);
      std::fflush(stdout);
    }
    std::printf("\nCPU/GPU: %.2f. Peak RSS %.0f MiB. Without the smoothing (the default of `facexfer transfer`): "
                "GPU path %.2f s, CPU reference %.2f s.\n\n",
                cpu_total / gpu_total, bench::peak_rss_mib(), gpu_unsmoothed, cpu_unsmoothed);
    bool measured = false;
    if (peer) {
      // Same target and truth as the evaluate protocol writes them, then the peer's one command.
      fs::create_directories(peer_out);
      const fs::path obj = peer_out / "target.obj", lmj = peer_out / "target.landmarks.json";
      if (!io::write_obj(target.neutral, obj).ok() || !io::write_landmarks_json(target.landmarks, lmj).ok())
        bench::die("cannot write the peer's inputs under " + peer_out.string());
      // The truth: the ICT deltas sampled at the new vertices (unscaled), in the raw format.
      const fs::path truth = peer_out / "truth";
      fs::create_directories(truth);
      nlohmann::ordered_json idx = {{"format", "facexfer-shapes-v1"}, {"method", "ground-truth"},
                                    {"vertex_count", n}, {"units", "cm"}, {"rest", "rest.f32"}};
      auto blob = [](const MatrixX3f& m) { return std::string(reinterpret_cast<const char*>(m.data()), size_t(m.size()) * 4); };
      (void)io::write_file_atomically(truth / "rest.f32", blob(target.neutral.V));
      nlohmann::ordered_json shapes = nlohmann::ordered_json::array();
      for (size_t k = 0; k < src.num_shapes(); ++k) {
        const MatrixX3f p = target.neutral.V + eval::sample_field(src.neutral, src.deltas[k], t.true_triangle, t.true_bary);
        (void)io::write_file_atomically(truth / (src.names[k] + ".f32"), blob(p));
        shapes.push_back({{"name", src.names[k]}, {"file", src.names[k] + ".f32"}});
      }
      idx["shapes"] = shapes;
      (void)io::write_file_atomically(truth / "index.json", idx.dump(1));
      // Blender with the environment this bench was started with, not the huge-page tunable
      // facexfer's processes add for themselves (host/core/process_memory.h).
      const std::string cmd = original_tunables_prefix() + peer_script.string() + " --out " + peer_out.string() +
                              " --source-neutral " + (ict / "generic_neutral_mesh.obj").string() + " --source-shapes " +
                              ict.string() + " --target " + obj.string() + " --truth " + truth.string() +
                              " --source-landmarks " + (ict / "vertex_indices.json").string() + " --target-landmarks " +
                              lmj.string() + " --align similarity-unscaled --source-vertices 0-14061 > " +
                              (peer_out / "peer_table.md").string();
      std::fprintf(stderr, "[bench] running the peer: %s\n", cmd.c_str());
      const int rc = std::system(cmd.c_str());
      std::ifstream in(peer_out / "surface-deform" / "index.json");
      if (rc == 0 && in) {
        nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
        if (!j.is_discarded() && j.contains("timings")) {
          const auto& tm = j["timings"];
          const double sd = tm.value("total_s", 0.0);
          std::printf("Blender Surface Deform on the same target (measured in this run, %s): bind %.2f s + %zu shapes "
                      "%.2f s = **%.2f s** (its OBJ import and triangulation excluded; facexfer's times include "
                      "everything after loading).\n\n"
                      "| facexfer path | total s | Surface Deform / facexfer |\n|---|---|---|\n"
                      "| %s, with smoothing | %.2f | **%.2f** |\n| %s, without smoothing (the default) | %.2f | %.2f |\n"
                      "| CPU reference, with smoothing | %.2f | **%.2f** |\n"
                      "| CPU reference, without smoothing (the default) | %.2f | %.2f |\n\n",
                      j.value("method_version", "Blender").c_str(), tm.value("bind_s", 0.0), j["shapes"].size(),
                      tm.value("shapes_s", 0.0), sd, info.name.c_str(), gpu_total, sd / gpu_total, info.name.c_str(),
                      gpu_unsmoothed, sd / gpu_unsmoothed, cpu_total, sd / cpu_total, cpu_unsmoothed,
                      sd / cpu_unsmoothed);
          measured = true;
        }
      }
      if (!measured) std::printf("Surface Deform run failed (exit %d); see %s.\n\n", rc, peer_out.c_str());
    }
    if (!measured)
      std::printf("Surface Deform, QUOTED from issue 4 (not measured in this run; pass --peer with Blender installed): "
                  "0.43 s bind + 0.020 s per shape, about 1.6 s for 57 shapes on a ~40k target. facexfer GPU path "
                  "here: %.2f s (%.2f x that quoted figure).\n",
                  gpu_total, gpu_total / 1.6);
  }
  return 0;
}
