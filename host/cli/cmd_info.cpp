// facexfer info: what a mesh or rig file holds (sizes, bounds, morph targets, landmarks), as text
// or JSON.
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "host/cli/cli.h"
#include "host/io/rig.h"
#include "host/mesh/weld.h"

namespace facexfer::cli {
namespace {

constexpr const char* kName = "info";

// 26719 -> "26,719": the counts are read by people next to the data README's.
std::string grouped(int64_t n) {
  std::string s = std::to_string(n < 0 ? -n : n), out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (i > 0 && (s.size() - i) % 3 == 0) out += ',';
    out += s[i];
  }
  return n < 0 ? "-" + out : out;
}

std::string fixed(double x, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits + 2, x);
  return buf;
}

struct ShapeStats {
  int64_t moving = 0;      // vertices with a non-zero delta
  double max_norm = 0.0;   // largest displacement, file units
};

ShapeStats shape_stats(const MatrixX3f& D) {
  ShapeStats s;
  for (Eigen::Index i = 0; i < D.rows(); ++i) {
    const double n = D.row(i).cast<double>().norm();
    if (n > 0) ++s.moving;
    s.max_norm = std::max(s.max_norm, n);
  }
  return s;
}

int run_info(const Args& args) {
  const Command& self = commands().at(kName);
  if (args.positional().size() != 1)
    return usage_error(self, "expected one FILE or FOLDER, got " + std::to_string(args.positional().size()));
  const std::filesystem::path path = args.positional()[0];
  io::LoadRigOptions options;
  if (auto lm = args.get("landmarks")) options.landmarks = *lm;
  if (auto m = args.get("meshes")) options.meshes = split_names(*m);
  std::vector<std::string> notes;
  options.notes = &notes;
  io::GltfOrigin origin;  // a glTF's skins and the meshes --meshes left out
  options.gltf_origin = &origin;
  io::RigSource source;
  auto rig = io::load_rig(path, options, &source);
  if (!rig.ok()) return fail(kName, rig.status());
  for (const std::string& n : notes) std::cerr << "facexfer info: note: " << n << "\n";
  const Mesh& m = rig->neutral;
  // Per material: its triangles, and its textures as "slot: image".
  std::vector<int64_t> material_triangles(m.materials.size(), 0);
  for (int32_t k : m.face_material)
    if (k >= 0) ++material_triangles[size_t(k)];
  auto textures_of = [&](const Material& mat) {
    std::vector<std::pair<std::string, const TextureImage*>> out;
    static constexpr const char* kSlotNames[5] = {"base colour", "metallic-roughness", "normal", "occlusion", "emission"};
    const auto slots = mat.slots();
    for (size_t k = 0; k < slots.size(); ++k)
      if (slots[k]->image >= 0) out.emplace_back(kSlotNames[k], &m.images[size_t(slots[k]->image)]);
    return out;
  };

  int32_t ncomp = 0, nwelded = 0;
  (void)connected_components(m, &ncomp);
  // Seam copies (host/mesh/weld.h): vertices at the place of another, as transfer and map weld them.
  const int64_t copies = weld_coincident(m).copies();
  if (copies > 0) (void)welded_components(m, kSeamWeldTolerance, &nwelded);
  std::map<int32_t, int64_t> by_size;  // polygon corner count -> polygons
  for (int32_t s : m.polygon_sizes) ++by_size[s];
  const Bounds b = bounds(m.V);
  int64_t lm_vertices = 0;
  for (const auto& p : rig->landmarks.points) lm_vertices += p.triangle < 0;

  if (args.flag("json")) {
    nlohmann::json j;
    j["path"] = path.string();
    j["source"] = io::rig_source_name(source);
    j["vertices"] = m.num_vertices();
    j["triangles"] = m.num_faces();
    nlohmann::json sizes = nlohmann::json::object();
    for (auto [s, n] : by_size) sizes[std::to_string(s)] = n;
    j["polygons"] = {{"count", m.polygon_sizes.size()}, {"by_corners", sizes}};
    j["components"] = ncomp;
    j["seam_copies"] = copies;
    j["components_welded"] = copies > 0 ? nwelded : ncomp;
    j["bounds"] = {{"min", {b.min.x(), b.min.y(), b.min.z()}}, {"max", {b.max.x(), b.max.y(), b.max.z()}}};
    j["uv"] = m.has_uv();
    j["uv_count"] = m.has_uv() ? m.UV.rows() : 0;
    j["colors"] = m.has_colors();
    nlohmann::json groups = nlohmann::json::array();
    for (const auto& g : m.groups) groups.push_back({{"name", g.name}, {"vertices", g.vertices.size()}});
    j["groups"] = groups;
    nlohmann::json materials = nlohmann::json::array();
    for (size_t k = 0; k < m.materials.size(); ++k) {
      const Material& mat = m.materials[k];
      nlohmann::json tex = nlohmann::json::object();
      for (const auto& [slot, img] : textures_of(mat))
        tex[slot] = {{"image", img->name}, {"mime_type", img->mime_type}, {"bytes", img->bytes.size()}};
      materials.push_back({{"name", mat.name},
                           {"triangles", material_triangles[k]},
                           {"base_color", mat.base_color},
                           {"metallic", mat.metallic},
                           {"roughness", mat.roughness},
                           {"alpha_mode", mat.alpha_mode},
                           {"textures", tex}});
    }
    j["materials"] = materials;
    if (!origin.blocks.empty()) j["gltf"] = {{"skins", origin.skins}, {"meshes_left_out", origin.left_out}};
    j["landmarks"] = {{"present", !rig->landmarks.empty()},
                      {"count", rig->landmarks.points.size()},
                      {"vertices", lm_vertices},
                      {"surface_points", static_cast<int64_t>(rig->landmarks.points.size()) - lm_vertices}};
    nlohmann::json targets = nlohmann::json::array();
    for (size_t k = 0; k < rig->num_shapes(); ++k) {
      const ShapeStats s = shape_stats(rig->deltas[k]);
      targets.push_back({{"name", rig->names[k]}, {"moving_vertices", s.moving}, {"max_displacement", s.max_norm}});
    }
    j["morph_targets"] = targets;
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }

  auto row = [](const char* key) -> std::ostream& {
    std::cout << "  " << key;
    for (size_t i = std::string(key).size(); i < 16; ++i) std::cout << ' ';
    return std::cout;
  };
  std::cout << path.string() << " (" << io::rig_source_name(source) << ")\n";
  row("vertices") << grouped(m.num_vertices()) << "\n";
  row("triangles") << grouped(m.num_faces()) << "\n";
  row("polygons") << grouped(static_cast<int64_t>(m.polygon_sizes.size()));
  if (!by_size.empty()) {
    std::cout << " (";
    bool first = true;
    for (auto [s, n] : by_size) {
      std::cout << (first ? "" : ", ") << grouped(n) << " "
                << (s == 3 ? "triangles" : s == 4 ? "quads" : std::to_string(s) + "-gons");
      first = false;
    }
    std::cout << ")";
  }
  std::cout << "\n";
  row("components") << ncomp;
  if (copies > 0)
    std::cout << " (" << nwelded << " with its " << grouped(copies)
              << " seam copies welded: vertices at the place of another, which transfer moves alike)";
  std::cout << "\n";
  row("bounds") << "min (" << fixed(b.min.x()) << ", " << fixed(b.min.y()) << ", " << fixed(b.min.z()) << ")  max ("
                << fixed(b.max.x()) << ", " << fixed(b.max.y()) << ", " << fixed(b.max.z()) << ")  size ("
                << fixed(b.max.x() - b.min.x()) << " x " << fixed(b.max.y() - b.min.y()) << " x "
                << fixed(b.max.z() - b.min.z()) << ")\n";
  row("UVs") << (m.has_uv() ? "yes (" + grouped(m.UV.rows()) + " texture coordinates)" : std::string("no")) << "\n";
  row("vertex colours") << (m.has_colors() ? "yes" : "no") << "\n";
  row("groups") << (m.groups.empty() ? std::string("none") : std::to_string(m.groups.size())) << "\n";
  for (const auto& g : m.groups) std::cout << "      " << g.name << " (" << grouped(static_cast<int64_t>(g.vertices.size())) << " vertices)\n";
  if (origin.skins > 0 || origin.left_out > 0)
    // What `transfer` keeps by writing the file back whole (io::write_gltf_scene).
    row("scene") << origin.skins << " skin" << (origin.skins == 1 ? "" : "s") << ", " << origin.left_out << " mesh"
                 << (origin.left_out == 1 ? "" : "es")
                 << " left out (transfer writes the file back whole, with the morphs on these meshes)\n";
  row("materials") << (m.materials.empty() ? std::string("none") : std::to_string(m.materials.size())) << "\n";
  for (size_t k = 0; k < m.materials.size(); ++k) {
    std::cout << "      " << m.materials[k].name << " (" << grouped(material_triangles[k]) << " triangles";
    for (const auto& [slot, img] : textures_of(m.materials[k]))
      std::cout << "; " << slot << ": " << img->name << ", " << grouped(static_cast<int64_t>(img->bytes.size())) << " bytes";
    std::cout << ")\n";
  }
  if (rig->landmarks.empty())
    row("landmarks") << "no\n";
  else
    row("landmarks") << "yes, " << rig->landmarks.points.size() << " (" << lm_vertices << " vertices, "
                     << rig->landmarks.points.size() - static_cast<size_t>(lm_vertices) << " surface points)\n";
  row("morph targets") << rig->num_shapes() << (rig->num_shapes() ? "  (name: vertices moved, largest displacement)" : "") << "\n";
  for (size_t k = 0; k < rig->num_shapes(); ++k) {
    const ShapeStats s = shape_stats(rig->deltas[k]);
    std::cout << "    " << (k < 10 ? " " : "") << k << "  " << rig->names[k] << ": " << grouped(s.moving) << ", "
              << fixed(s.max_norm) << "\n";
  }
  return kExitOk;
}

const Register reg({kName, "show what a mesh or rig holds (sizes, bounds, morph targets, landmarks)",
                    "usage: facexfer info FILE|FOLDER [--json] [--landmarks FILE] [--meshes a,b]\n\n"
                    "Loads a mesh or rig the way every other command does and describes it: vertices,\n"
                    "triangles, the polygons they came from, connected components, bounds (file units),\n"
                    "UVs, vertex colours, OBJ groups, materials (with their triangles and texture images),\n"
                    "landmarks, and each morph target with the number of vertices it moves and its largest\n"
                    "displacement. What of the materials was left out (a missing library or texture) is\n"
                    "noted on stderr.\n\n"
                    "FILE|FOLDER is one of:\n"
                    "  face.glb / face.gltf   every mesh of its scene, at its place, with the morph targets\n"
                    "  face.obj               a mesh without morph targets\n"
                    "  FOLDER                 OBJs of one topology: an ICT FaceKit folder, a Jeeliz folder\n"
                    "                         (base.obj + morph_N.obj), or neutral.obj + expressions\n"
                    "Landmarks come from --landmarks, else a sidecar (face.landmarks.json next to a file,\n"
                    "landmarks.json in a folder), else the file itself.\n\n"
                    "  --json             machine-readable output on stdout\n"
                    "  --landmarks FILE   read the 68 landmarks from FILE (JSON, see io/landmarks_json.h)\n"
                    "  --meshes a,b       of a .glb/.gltf, only these meshes (node or mesh names; the groups\n"
                    "                     line lists a file's meshes)\n\n"
                    "example: facexfer info ../shared/data/ict-facekit\n",
                    {"json"}, {"landmarks", "meshes"}, run_info});

}  // namespace
}  // namespace facexfer::cli
