// facexfer convert: any rig input (OBJ folder, OBJ, glTF/GLB) to a GLB/glTF rig or an OBJ.
#include <chrono>
#include <cstdio>
#include <iostream>

#include "host/cli/cli.h"
#include "host/core/file_util.h"
#include "host/io/gltf.h"
#include "host/io/obj.h"
#include "host/io/rig.h"
#include "host/transfer/arkit.h"

namespace facexfer::cli {
namespace {

constexpr const char* kName = "convert";

std::string format(const char* fmt, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, x);
  return buf;
}

int run_convert(const Args& args) {
  const Command& self = commands().at(kName);
  if (args.positional().size() != 1)
    return usage_error(self, "expected one input FILE or FOLDER, got " + std::to_string(args.positional().size()));
  auto output = args.get("output");
  if (!output) return usage_error(self, "missing -o OUT (.glb, .gltf or .obj)");
  const std::filesystem::path in = args.positional()[0], out = *output;
  // Checked before loading: a wrong extension should not cost a 155 MB read first.
  const std::string ext = io::lower_extension(out);
  if (ext != ".glb" && ext != ".gltf" && ext != ".obj")
    return usage_error(self, "the output must end in .glb, .gltf or .obj, got '" + out.string() + "'");
  if (Status s = check_outputs(args, {"output"}); !s.ok()) return fail(kName, s);

  const auto t0 = std::chrono::steady_clock::now();
  io::LoadRigOptions options;
  if (auto lm = args.get("landmarks")) options.landmarks = *lm;
  if (auto m = args.get("meshes")) options.meshes = split_names(*m);
  std::vector<std::string> notes;
  options.notes = &notes;
  io::RigSource source;
  auto rig = io::load_rig(in, options, &source);
  if (!rig.ok()) return fail(kName, rig.status());
  for (const std::string& n : notes) std::cerr << "facexfer convert: note: " << n << "\n";
  if (Status s = apply_texture_option(args, rig->neutral, in.string()); !s.ok()) return fail(kName, s);
  const double t_read = seconds_since(t0);
  if (args.flag("arkit-names")) {
    const transfer::ArkitNames plan = transfer::arkit_names(rig->names);
    transfer::apply_arkit_names(plan, *rig);
    std::cerr << "facexfer convert: ARKit names: " << transfer::describe(plan) << "\n";
  }

  const auto t1 = std::chrono::steady_clock::now();
  std::string written;
  if (ext == ".obj") {
    if (Status s = io::write_obj(rig->neutral, out); !s.ok()) return fail(kName, s);
    written = "neutral mesh only";
    if (rig->num_shapes() > 0 || !rig->landmarks.empty())
      std::cerr << "facexfer convert: note: OBJ holds one mesh: " << rig->num_shapes()
                << " expressions and the landmarks are not written (use .glb to keep them)\n";
  } else {
    io::GltfWriteStats stats;
    if (Status s = io::write_gltf(*rig, out, {}, &stats); !s.ok()) return fail(kName, s);
    written = format("%.1f MB", static_cast<double>(stats.bytes) / 1e6) + ", " + std::to_string(stats.sparse_targets) +
              " sparse + " + std::to_string(stats.dense_targets) + " dense morph targets";
  }
  const double t_write = seconds_since(t1);
  std::cerr << "facexfer convert: " << in.string() << " (" << io::rig_source_name(source) << ": "
            << rig->neutral.num_vertices() << " vertices, " << rig->neutral.num_faces() << " triangles, "
            << rig->num_shapes() << " expressions, " << rig->landmarks.points.size() << " landmarks"
            << (rig->neutral.materials.empty() ? std::string() : ", " + describe_materials(rig->neutral)) << ") -> "
            << out.string() << " (" << written << ") in " << format("%.2f", t_read + t_write) << " s (read "
            << format("%.2f", t_read) << " s, write " << format("%.2f", t_write) << " s)\n";
  return kExitOk;
}

const Register reg({kName, "convert a rig (OBJ folder, OBJ, glTF) to GLB/glTF with named morph targets, or OBJ",
                    "usage: facexfer convert IN -o OUT [--landmarks FILE] [--meshes a,b] [--texture IMG]\n"
                    "                        [--arkit-names]\n\n"
                    "Reads a mesh or rig and writes it again. IN is one of:\n"
                    "  face.glb / face.gltf   every mesh of its scene, at its place, with the morph targets\n"
                    "  face.obj               a mesh without morph targets\n"
                    "  FOLDER                 OBJs of one topology: ICT FaceKit (generic_neutral_mesh.obj,\n"
                    "                         expressions named by file, landmarks from vertex_indices.json),\n"
                    "                         Jeeliz (base.obj + morph_N.obj, named smileRight...), or\n"
                    "                         neutral.obj / base.obj + expression OBJs named by file,\n"
                    "                         or a lone OBJ (that mesh)\n"
                    "OUT by extension:\n"
                    "  .glb    binary glTF: positions, normals, UVs, colours, one morph target per\n"
                    "          expression (named in mesh.extras.targetNames), the landmarks in extras,\n"
                    "          the materials (an OBJ's MTL, a glTF's) with their PNG/JPEG textures, one\n"
                    "          primitive per material\n"
                    "  .gltf   the same as JSON with embedded buffers\n"
                    "  .obj    the neutral mesh only, with its original polygons, and its materials as an\n"
                    "          MTL library and images beside it (OUT.mtl, skin.png)\n"
                    "The output is written atomically: after a failure no file (or temporary) is left.\n"
                    "A one-line summary with timings goes to stderr.\n\n"
                    "  -o, --output OUT   the file to write\n"
                    "  --landmarks FILE   the 68 landmarks (JSON, see io/landmarks_json.h); default: a\n"
                    "                     sidecar next to IN, else those in IN\n"
                    "  --meshes a,b       of a .glb/.gltf IN, only these meshes (node or mesh names)\n"
                    "  --texture IMG      a PNG or JPEG colour map for a mesh without materials (the\n"
                    "                     fox's diffuse_fox.jpg): the output's one material shows it\n"
                    "  --arkit-names      name the morph targets as ARKit does (eyeBlink_L: eyeBlinkLeft),\n"
                    "                     adding browInnerUp and cheekPuff as the sums of left and right\n"
                    "                     halves; shapes ARKit lacks keep their names\n\n"
                    "example: facexfer convert ../shared/data/ict-facekit -o ict.glb\n",
                    {"arkit-names"}, {"output", "landmarks", "meshes", "texture"}, run_convert});

}  // namespace
}  // namespace facexfer::cli
