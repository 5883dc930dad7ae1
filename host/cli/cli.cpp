#include "host/cli/cli.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>

#include "host/core/file_util.h"
#include "host/io/texture.h"
#include "host/render/image_io.h"

namespace facexfer::cli {

namespace {
std::map<std::string, Command>& registry() {
  static std::map<std::string, Command> r;
  return r;
}
}  // namespace

Register::Register(Command c) { registry().emplace(c.name, std::move(c)); }
const std::map<std::string, Command>& commands() { return registry(); }

Result<Args> Args::parse(const std::vector<std::string>& argv, const std::set<std::string>& flags,
                         const std::set<std::string>& options) {
  Args a;
  bool only_positional = false;
  for (size_t i = 0; i < argv.size(); ++i) {
    std::string s = argv[i];
    if (only_positional || s.size() < 2 || s[0] != '-' || s == "-") {
      a.positional_.push_back(s);
      continue;
    }
    if (s == "--") {
      only_positional = true;
      continue;
    }
    if (s == "-o") s = "--output";
    if (s.rfind("--", 0) != 0) return error("unknown option '" + s + "'");
    std::string name = s.substr(2), value;
    bool has_value = false;
    if (auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_value = true;
    }
    if (flags.count(name)) {
      if (has_value) return error("option '--" + name + "' takes no value");
      a.flags_.insert(name);
    } else if (options.count(name)) {
      if (!has_value) {
        if (i + 1 >= argv.size()) return error("option '--" + name + "' needs a value");
        value = argv[++i];
      }
      a.options_.emplace(name, value);
    } else {
      return error("unknown option '--" + name + "'");
    }
  }
  return a;
}

std::optional<std::string> Args::get(const std::string& name) const {
  auto range = options_.equal_range(name);
  if (range.first == range.second) return std::nullopt;
  return std::prev(range.second)->second;  // the last one given wins
}

std::string Args::get_or(const std::string& name, const std::string& fallback) const {
  auto v = get(name);
  return v ? *v : fallback;
}

std::vector<std::string> Args::get_all(const std::string& name) const {
  std::vector<std::string> out;
  auto range = options_.equal_range(name);
  for (auto it = range.first; it != range.second; ++it) out.push_back(it->second);
  return out;
}

Result<double> Args::get_double(const std::string& name, double fallback) const {
  auto v = get(name);
  if (!v) return fallback;
  char* end = nullptr;
  errno = 0;
  double d = std::strtod(v->c_str(), &end);
  if (errno || end == v->c_str() || *end) return error("option '--" + name + "' expects a number, got '" + *v + "'");
  return d;
}

Result<long> Args::get_int(const std::string& name, long fallback) const {
  auto v = get(name);
  if (!v) return fallback;
  char* end = nullptr;
  errno = 0;
  long d = std::strtol(v->c_str(), &end, 10);
  if (errno || end == v->c_str() || *end) return error("option '--" + name + "' expects an integer, got '" + *v + "'");
  return d;
}

Result<std::unique_ptr<vk::Context>> open_device(const Args& args) {
  if (args.flag("cpu")) {
    std::cerr << "[device] CPU reference\n";
    return std::unique_ptr<vk::Context>();
  }
  FX_ASSIGN_OR_RETURN(vk::Context ctx, vk::Context::create(args.get_or("device", "")));
  const vk::PhysicalDeviceInfo& info = ctx.device->info();
  if (!args.get("device") && info.type == VK_PHYSICAL_DEVICE_TYPE_CPU) {
    // No GPU: the default device is a Vulkan driver on the CPU (lavapipe). The C++ reference
    // runs the same kernels on the same cores several times faster (bench/README.md), with the
    // same results, so it is the default there; --device still picks the driver.
    std::cerr << "[device] CPU reference (no GPU; the only Vulkan device, " << info.name
              << ", is a CPU driver: --device " << info.index << " runs the kernels on it)\n";
    return std::unique_ptr<vk::Context>();
  }
  std::cerr << "[device] " << info.name << " (" << vk::device_type_name(info.type) << ")\n";
  return std::make_unique<vk::Context>(std::move(ctx));
}

Result<MappingChoice> parse_mapping_choice(const Args& args) {
  MappingChoice c;
  const std::string carry = args.get_or("carry", "thin-plate");
  if (carry == "super-triangles") {
    c.carry = mapping::Carry::kSuperTriangles;
  } else if (carry == "thin-plate-direct") {
    c.carry = mapping::Carry::kThinPlateDirect;
  } else if (carry != "thin-plate") {
    return error("--carry: '" + carry + "' is not thin-plate, thin-plate-direct or super-triangles");
  }
  const std::string map = args.get_or("displacement-map", "similarity");
  if (map == "affine") {
    c.affine = true;
  } else if (map != "similarity") {
    return error("--displacement-map: '" + map + "' is not similarity or affine");
  }
  const std::string scale = args.get_or("displacement-scale", "auto");
  if (scale == "auto") {
    c.scale = 0;
  } else if (scale == "size") {
    c.scale = -1;
  } else {
    char* end = nullptr;
    c.scale = std::strtod(scale.c_str(), &end);
    if (end == scale.c_str() || *end != 0 || !(c.scale > 0) || !std::isfinite(c.scale))
      return error("--displacement-scale: '" + scale + "' is not auto, size or a positive number");
  }
  return c;
}

std::vector<std::string> split_names(const std::string& text) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find(',', start);
    if (end == std::string::npos) end = text.size();
    const size_t a = text.find_first_not_of(' ', start);
    if (a != std::string::npos && a < end) out.push_back(text.substr(a, text.find_last_not_of(' ', end - 1) - a + 1));
    start = end + 1;
  }
  return out;
}

std::string describe_materials(const Mesh& mesh) {
  if (mesh.materials.empty()) return "";
  std::string names;
  for (size_t k = 0; k < mesh.materials.size() && k < 6; ++k) names += (k ? ", " : "") + mesh.materials[k].name;
  if (mesh.materials.size() > 6) names += ", ...";
  const size_t n = mesh.materials.size(), t = mesh.images.size();
  return std::to_string(n) + (n == 1 ? " material (" : " materials (") + names + "), " + std::to_string(t) +
         (t == 1 ? " texture image" : " texture images");
}

Result<std::optional<render::ImageRGBA8>> render_texture(const Args& args, const Mesh& mesh, const std::string& command) {
  if (auto t = args.get("texture")) {
    FX_ASSIGN_OR_RETURN(render::ImageRGBA8 image, render::read_image(*t));
    return std::optional<render::ImageRGBA8>(std::move(image));
  }
  bool several = false;
  const TextureImage* own = io::shared_base_color_image(mesh, &several);
  if (!own) {
    if (several)
      std::cerr << command << ": note: the mesh's materials show different colour maps (or some none); drawn "
                << "without them (--texture IMG lays one over all)\n";
    return std::optional<render::ImageRGBA8>();
  }
  FX_ASSIGN_OR_RETURN(render::ImageRGBA8 image, render::decode_image(own->bytes, own->name));
  std::cerr << command << ": textured with the mesh's " << own->name << "\n";
  return std::optional<render::ImageRGBA8>(std::move(image));
}

Status check_outputs(const Args& args, std::initializer_list<const char*> files, std::initializer_list<const char*> folders) {
  auto label = [](const std::string& o) { return o == "output" ? std::string("-o") : "--" + o; };
  for (const char* o : files)
    if (auto p = args.get(o)) FX_RETURN_IF_ERROR(io::check_can_write(*p).with_context(label(o)));
  for (const char* o : folders)
    if (auto p = args.get(o)) FX_RETURN_IF_ERROR(io::check_can_write_folder(*p).with_context(label(o)));
  return ok_status();
}

Status require_triangles(const Mesh& mesh, const std::string& what) {
  if (mesh.num_faces() > 0) return ok_status();
  return error(what + ": the mesh has no triangles (" + std::to_string(mesh.num_vertices()) +
               " vertices, no faces): faces are mapped by their surfaces");
}

Status apply_texture_option(const Args& args, Mesh& mesh, const std::string& what) {
  const auto path = args.get("texture");
  if (!path) return ok_status();
  auto image = io::read_texture_image(*path);
  if (!image.ok()) return image.status().with_context("--texture");
  const std::string name = std::filesystem::path(*path).stem().string();
  return io::attach_base_color_texture(mesh, std::move(*image), name, what).with_context("--texture " + *path);
}

Result<Eigen::Vector3f> parse_vec3(const std::string& text, const std::string& what) {
  std::stringstream ss(text);
  Eigen::Vector3f v;
  char c1 = 0, c2 = 0;
  if (!(ss >> v.x() >> c1 >> v.y() >> c2 >> v.z()) || c1 != ',' || c2 != ',' || !(ss >> std::ws).eof() ||
      !v.allFinite() || v.norm() == 0.f) {
    return error("--" + what + " expects a non-zero X,Y,Z vector, got '" + text + "'");
  }
  return v;
}

int fail(const std::string& command, const Status& status) {
  std::cerr << "facexfer " << command << ": error: " << status.message() << "\n";
  return kExitFailure;
}

int usage_error(const Command& command, const std::string& message) {
  std::cerr << "facexfer " << command.name << ": " << message << "\n\n" << command.usage << "\n";
  return kExitUsage;
}

}  // namespace facexfer::cli
