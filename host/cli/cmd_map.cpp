// facexfer map: the mapping of every target vertex onto the source surface (DESIGN §3), written to
// a mapping file that many transfers can share (host/mapping/mapping_io.h).
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <iostream>

#include "host/cli/cli.h"
#include "host/cli/find_landmarks.h"
#include "host/core/context.h"
#include "host/io/landmarks_json.h"
#include "host/io/obj.h"
#include "host/io/rig.h"
#include "host/mapping/build_mapping.h"
#include "host/mapping/mapping_io.h"
#include "host/mesh/weld.h"
#include "host/transfer/transfer_rig.h"

namespace facexfer::cli {
namespace {

namespace fs = std::filesystem;

struct Input {
  Mesh mesh;
  Landmarks landmarks;
  fs::path mesh_path, landmarks_path;
  // With `seams` asked: the mesh's copies that every shape of its rig moves alike
  // (transfer::source_seams, as `transfer` welds a source), when it has shapes and copies.
  Weld seams;
};

// A mesh and its landmarks: an OBJ, a glTF/GLB file (its neutral: what `reconstruct`, `convert`
// and `transfer` write), or a rig folder's neutral (only the neutral is read: the mapping needs no
// expressions). Landmarks: `explicit_landmarks`, else a sidecar "<stem>.landmarks.json" /
// "<name>.landmarks.json" next to the mesh, else the folder's built-in file (ICT
// vertex_indices.json) or the glTF file's own; none found: empty landmarks.
Result<Input> load_input(const fs::path& path, const std::string& explicit_landmarks,
                         const std::vector<std::string>& meshes, bool seams = false) {
  Input in;
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  // A glTF, or meshes chosen by name (load_rig refuses them for anything but a glTF).
  if (!meshes.empty() || (!fs::is_directory(path) && (ext == ".glb" || ext == ".gltf"))) {
    io::LoadRigOptions o;
    o.landmarks = explicit_landmarks;
    o.meshes = meshes;
    FX_ASSIGN_OR_RETURN(Rig rig, io::load_rig(path, o));
    if (seams && rig.num_shapes() > 0) in.seams = transfer::source_seams(rig);
    in.mesh = std::move(rig.neutral);
    in.landmarks = std::move(rig.landmarks);
    in.mesh_path = path;
    // A sidecar, when load_rig took one, or the file's own landmarks.
    if (!in.landmarks.empty()) in.landmarks_path = explicit_landmarks.empty() ? path : fs::path(explicit_landmarks);
    return in;
  }
  fs::path builtin;
  if (fs::is_directory(path)) {
    FX_ASSIGN_OR_RETURN(io::RigFolder folder, io::scan_rig_folder(path));
    in.mesh_path = folder.neutral;
    builtin = folder.landmarks;
  } else {
    in.mesh_path = path;
  }
  FX_ASSIGN_OR_RETURN(in.mesh, io::read_obj(in.mesh_path));
  // A rig folder's expressions are read only where its neutral has copies to weld (ICT FaceKit's
  // 468 coincident vertices: the 57 expressions, about 0.2 s).
  if (seams && fs::is_directory(path)) {
    const Csr runs = coincident_runs(in.mesh, kSeamWeldTolerance);
    if (runs.items.size() > runs.offsets.size() - 1) {
      FX_ASSIGN_OR_RETURN(Rig rig, io::load_rig(path));
      if (rig.num_shapes() > 0 && rig.neutral.num_vertices() == in.mesh.num_vertices()) in.seams = transfer::source_seams(rig);
    }
  }
  std::vector<fs::path> tries;
  if (!explicit_landmarks.empty()) {
    tries.push_back(explicit_landmarks);
  } else {
    const fs::path dir = in.mesh_path.parent_path();
    tries = {dir / (in.mesh_path.stem().string() + ".landmarks.json"),
             dir / (in.mesh_path.filename().string() + ".landmarks.json")};
    if (!builtin.empty()) tries.push_back(builtin);
  }
  for (const fs::path& p : tries) {
    if (!explicit_landmarks.empty() || fs::exists(p)) {
      FX_ASSIGN_OR_RETURN(in.landmarks, io::read_landmarks_json(p, in.mesh));
      in.landmarks_path = p;
      return in;
    }
  }
  return in;  // no landmarks: run_map finds them, or says so
}

void print_comparison(const mapping::MappingReport& gpu, const mapping::MappingReport& cpu, const Mapping& a,
                      const Mapping& b) {
  std::cout << "time per step, ms (" << gpu.device << " | CPU reference):\n";
  for (size_t i = 0; i < gpu.steps.size() && i < cpu.steps.size(); ++i)
    std::printf("  %-18s %10.1f | %10.1f\n", gpu.steps[i].name.c_str(), gpu.steps[i].ms, cpu.steps[i].ms);
  std::printf("  %-18s %10.1f | %10.1f\n", "total", gpu.total_ms, cpu.total_ms);
  int64_t region_diff = 0, tri_diff = 0;
  double max_bary = 0, max_off = 0;
  for (size_t i = 0; i < a.region.size(); ++i) {
    region_diff += a.region[i] != b.region[i];
    tri_diff += a.source_triangle[i] != b.source_triangle[i];
    if (a.source_triangle[i] == b.source_triangle[i]) {
      max_bary = std::max(max_bary, double((a.bary.row(i) - b.bary.row(i)).cwiseAbs().maxCoeff()));
      max_off = std::max(max_off, double(std::abs(a.offset[i] - b.offset[i])));
    }
  }
  std::printf("parity GPU vs CPU: regions differ at %lld, triangles at %lld of %zu; max |bary diff| %.2e, "
              "max |offset diff| %.2e\n",
              (long long)region_diff, (long long)tri_diff, a.region.size(), max_bary, max_off);
}

int run_map(const Args& args) {
  const Command& self = commands().at("map");
  if (args.positional().size() != 2) return usage_error(self, "expected SOURCE and TARGET");
  const auto out = args.get("output");
  if (!out) return usage_error(self, "missing -o MAPPING");
  mapping::MappingOptions options;
  auto k = args.get_int("knn", options.knn_k);
  if (!k.ok()) return usage_error(self, k.status().message());
  if (*k < 1) return usage_error(self, "--knn must be at least 1");
  options.knn_k = static_cast<int32_t>(*k);
  auto cos = args.get_double("normal-cos", options.normal_cos);
  if (!cos.ok()) return usage_error(self, cos.status().message());
  options.normal_cos = *cos;
  auto disp = parse_mapping_choice(args);
  if (!disp.ok()) return usage_error(self, disp.status().message());
  options.displacement_map = disp->affine ? mapping::DisplacementMap::kAffine : mapping::DisplacementMap::kSimilarity;
  options.displacement_scale = disp->scale;
  options.carry = disp->carry;
  options.weld_seams = !args.flag("no-weld-seams");
  if (Status s = check_outputs(args, {"output"}); !s.ok()) return fail("map", s);

  std::cerr << "[map] reading " << args.positional()[0] << " and " << args.positional()[1] << "\n";
  auto source = load_input(args.positional()[0], args.get_or("source-landmarks", ""),
                           split_names(args.get_or("source-meshes", "")), /*seams=*/options.weld_seams);
  if (!source.ok()) return fail("map", source.status());
  auto target = load_input(args.positional()[1], args.get_or("target-landmarks", ""),
                           split_names(args.get_or("target-meshes", "")));
  if (!target.ok()) return fail("map", target.status());
  for (const auto& [in, name] : {std::pair{&*source, args.positional()[0]}, std::pair{&*target, args.positional()[1]}})
    if (Status s = require_triangles(in->mesh, name); !s.ok()) return fail("map", s);
  // As transfer does: a face without landmarks gets them found, unless --no-find-landmarks.
  for (auto [what, in] : {std::pair{"source", &*source}, std::pair{"target", &*target}}) {
    if (!in->landmarks.empty()) continue;
    const FindLandmarksOptions fo{args.get_or("device", ""), split_names(args.get_or(std::string(what) + "-meshes", "")), ""};
    auto found = landmarks_of_face_without("map", what, in->mesh_path.string(), in->mesh,
                                           args.flag("no-find-landmarks"), fo);
    if (!found.ok()) return fail("map", found.status());
    in->landmarks = std::move(*found);
    in->landmarks_path = "found by `facexfer landmarks`";
  }
  std::cout << "source: " << source->mesh_path.string() << " (landmarks " << source->landmarks_path.string() << ")\n"
            << "target: " << target->mesh_path.string() << " (landmarks " << target->landmarks_path.string() << ")\n";

  auto ctx = open_device(args);
  if (!ctx.ok()) return fail("map", ctx.status());
  const vk::Device* device = *ctx ? (*ctx)->device.get() : nullptr;
  mapping::MappingReport report;
  std::cerr << "[map] mapping on " << (device ? device->info().name : "the CPU reference") << "\n";
  options.source_weld = source->seams;  // as `transfer` welds the source
  auto m = mapping::build_mapping(source->mesh, source->landmarks, target->mesh, target->landmarks, options, device,
                                  &report);
  if (!m.ok()) return fail("map", m.status());
  std::cout << report.format(!args.flag("brief"));
  if (args.flag("compare") && device) {
    std::cerr << "[map] again with the CPU reference\n";
    mapping::MappingReport cpu_report;
    auto cpu = mapping::build_mapping(source->mesh, source->landmarks, target->mesh, target->landmarks, options,
                                      nullptr, &cpu_report);
    if (!cpu.ok()) return fail("map", cpu.status());
    print_comparison(report, cpu_report, *m, *cpu);
  }
  if (Status s = mapping::write_mapping(*m, *out); !s.ok()) return fail("map", s);
  std::cout << "wrote " << *out << "\n";
  return kExitOk;
}

const Register reg({"map", "map every target vertex onto the source surface (the mapping stage)",
                    std::string("usage: facexfer map SOURCE TARGET -o MAPPING [options]\n\n"
                                "For every TARGET vertex, where it lives on the SOURCE surface: the source\n"
                                "triangle, barycentric coordinates and normal offset (DESIGN §3). Both faces are\n"
                                "aligned on their 68 landmarks, cut into 97 super-triangles, each vertex is\n"
                                "classified into one (KNN over mesh neighbours for the rest), carried into the\n"
                                "source by the landmarks' thin-plate splines through their midway shape, so that\n"
                                "mapping B onto A inverts A onto B (or --carry super-triangles: its\n"
                                "super-triangle's affine map) and projected onto the nearest source triangle of\n"
                                "that region that faces its way. SOURCE and TARGET are OBJ files, glTF/GLB\n"
                                "files (their landmarks taken from the file unless given) or rig folders\n"
                                "(ICT FaceKit, Jeeliz); only the neutral is read.\n\n"
                                "Writes MAPPING (binary, see host/mapping/mapping_io.h), which `facexfer transfer`\n"
                                "reuses, and prints a report: coverage, points per region, points labelled by KNN,\n"
                                "projection distances, time per step, device.\n\n"
                                "options:\n"
                                "  -o, --output MAPPING       the mapping file to write\n"
                                "  --source-landmarks FILE    landmark JSON for SOURCE (default: <mesh stem>.landmarks.json\n"
                                "                             beside it, or the folder's own, e.g. ICT vertex_indices.json)\n"
                                "  --target-landmarks FILE    the same for TARGET (a face with none gets them found\n"
                                "                             as `facexfer landmarks` finds them)\n"
                                "  --no-find-landmarks        fail on a face without landmarks instead\n"
                                "  --source-meshes a,b        of a .glb/.gltf SOURCE, only these meshes (node or mesh\n"
                                "                             names; default every mesh);  --target-meshes a,b  for TARGET\n"
                                "  --knn K                    KNN relabel: labelled neighbours needed (default 2)\n"
                                "  --normal-cos C             normal agreement of the projection, cos of the largest\n"
                                "                             angle (default 0.3)\n"
                                "  --no-weld-seams            map each copy of a seam's vertices on its own (by\n"
                                "                             default the target's copies at one place are mapped as\n"
                                "                             one vertex, and the source's that every shape of its rig\n"
                                "                             moves alike, as `transfer` welds them)\n") +
                        kMappingChoiceHelp +
                        std::string(
                                "  --compare                  also run the CPU reference: times side by side and parity\n"
                                "  --brief                    leave the per-region counts out of the report\n") +
                        kDeviceHelp,
                    {"cpu", "compare", "brief", "no-find-landmarks", "no-weld-seams"},
                    {"output", "device", "knn", "normal-cos", "source-landmarks", "target-landmarks", "source-meshes",
                     "target-meshes", "carry", "displacement-map", "displacement-scale"},
                    run_map});

}  // namespace
}  // namespace facexfer::cli
