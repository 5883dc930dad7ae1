#include "host/io/mtl.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "host/core/file_util.h"
#include "host/io/texture.h"

namespace facexfer::io {

namespace {

std::vector<std::string> split_blanks(std::string_view line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ' ' || c == '\t' || c == '\r') {
      if (!cur.empty()) out.push_back(std::move(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) out.push_back(std::move(cur));
  return out;
}

bool parse_number(const std::string& s, float& x) {
  char* end = nullptr;
  x = std::strtof(s.c_str(), &end);
  return end != s.c_str() && *end == '\0' && std::isfinite(x);
}

// Arguments each map option takes (MTL spec): numbers, or one word.
int option_arguments(const std::string& opt, bool& numbers) {
  numbers = true;
  if (opt == "-o" || opt == "-s" || opt == "-t") return 3;  // 1 to 3, trailing ones optional
  if (opt == "-mm") return 2;
  if (opt == "-bm" || opt == "-boost" || opt == "-texres") return 1;
  numbers = false;
  if (opt == "-blendu" || opt == "-blendv" || opt == "-clamp" || opt == "-cc" || opt == "-imfchan" || opt == "-type")
    return 1;
  return -1;
}

}  // namespace

Result<MtlLibrary> parse_mtl(std::string_view text, const std::string& name, const std::filesystem::path& folder,
                             std::vector<std::string>* notes) {
  MtlLibrary lib;
  std::map<std::string, int32_t> image_of;  // texture path -> its image
  auto note = [&](const std::string& s) {
    if (notes) notes->push_back(s);
  };
  Material* cur = nullptr;
  bool alpha_from_d = false;
  std::istringstream in{std::string(text)};
  std::string line;
  int64_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string where = name + ":" + std::to_string(line_no);
    const size_t hash = line.find('#');
    std::vector<std::string> tok = split_blanks(std::string_view(line).substr(0, hash));
    if (tok.empty()) continue;
    std::string key = tok[0];
    std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return std::tolower(c); });
    if (key == "newmtl") {
      std::string nm;
      for (size_t i = 1; i < tok.size(); ++i) nm += (i > 1 ? " " : "") + tok[i];
      if (nm.empty()) return error(where + ": newmtl without a name");
      lib.materials.push_back(Material{});
      cur = &lib.materials.back();
      cur->name = nm;
      cur->metallic = 0.0f;  // OBJ materials are dielectric unless Pm says otherwise
      alpha_from_d = false;
      continue;
    }
    if (!cur) return error(where + ": '" + tok[0] + "' before the first newmtl");
    auto numbers = [&](size_t want, float* out) -> Status {
      if (tok.size() < 1 + want) {
        if (want == 3 && tok.size() == 2) {  // "Kd 0.8": one value for all three
          if (!parse_number(tok[1], out[0])) return error(where + ": '" + tok[1] + "' is not a number");
          out[1] = out[2] = out[0];
          return ok_status();
        }
        return error(where + ": " + tok[0] + " needs " + std::to_string(want) + " number(s)");
      }
      for (size_t i = 0; i < want; ++i)
        if (!parse_number(tok[1 + i], out[i])) return error(where + ": '" + tok[1 + i] + "' is not a number");
      return ok_status();
    };
    auto texture = [&](TextureSlot& slot) -> Status {
      size_t i = 1;
      for (; i < tok.size() && tok[i].size() > 1 && tok[i][0] == '-'; ) {
        bool numeric = false;
        const int n = option_arguments(tok[i], numeric);
        if (n < 0) break;  // not an option: a file name that starts with '-'
        const std::string opt = tok[i++];
        int taken = 0;
        float x = 0;
        bool moved = false;
        while (taken < n && i < tok.size() && (!numeric || parse_number(tok[i], x))) {
          if (opt == "-bm" && taken == 0) slot.scale = x;
          moved = moved || (opt == "-o" && x != 0.0f) || (opt == "-s" && x != 1.0f);
          ++i, ++taken;
        }
        if (moved) note(where + ": the texture's " + opt + " (moved or scaled on the UVs) is left out");
      }
      std::string file;
      for (; i < tok.size(); ++i) file += (file.empty() ? "" : " ") + tok[i];
      if (file.empty()) return error(where + ": " + tok[0] + " without a file name");
      std::replace(file.begin(), file.end(), '\\', '/');
      const std::filesystem::path path = folder / file;
      const std::string key_path = path.lexically_normal().string();
      if (auto it = image_of.find(key_path); it != image_of.end()) {
        slot.image = it->second;
        return ok_status();
      }
      Result<TextureImage> img = read_texture_image(path);
      if (!img.ok()) {
        note(where + ": material '" + cur->name + "': its " + tok[0] + " is left out: " + img.status().message());
        slot.image = -1;
        return ok_status();
      }
      slot.image = static_cast<int32_t>(lib.images.size());
      image_of.emplace(key_path, slot.image);
      lib.images.push_back(std::move(*img));
      return ok_status();
    };
    float v[3] = {0, 0, 0};
    if (key == "kd") {
      FX_RETURN_IF_ERROR(numbers(3, v));
      for (int c = 0; c < 3; ++c) cur->base_color[size_t(c)] = std::clamp(v[c], 0.0f, 1.0f);
    } else if (key == "d" || key == "tr") {
      FX_RETURN_IF_ERROR(numbers(1, v));
      if (key == "d") alpha_from_d = true;
      else if (alpha_from_d) continue;  // d wins over Tr
      const float alpha = std::clamp(key == "d" ? v[0] : 1.0f - v[0], 0.0f, 1.0f);
      cur->base_color[3] = alpha;
      cur->alpha_mode = alpha < 1.0f ? "BLEND" : "OPAQUE";
    } else if (key == "ns") {
      FX_RETURN_IF_ERROR(numbers(1, v));
      cur->roughness = 1.0f - std::sqrt(std::clamp(v[0], 0.0f, 1000.0f) / 1000.0f);
    } else if (key == "pr") {
      FX_RETURN_IF_ERROR(numbers(1, v));
      cur->roughness = std::clamp(v[0], 0.0f, 1.0f);
    } else if (key == "pm") {
      FX_RETURN_IF_ERROR(numbers(1, v));
      cur->metallic = std::clamp(v[0], 0.0f, 1.0f);
    } else if (key == "ke") {
      FX_RETURN_IF_ERROR(numbers(3, v));
      for (int c = 0; c < 3; ++c) cur->emissive[size_t(c)] = std::clamp(v[c], 0.0f, 1.0f);
    } else if (key == "map_kd") {
      FX_RETURN_IF_ERROR(texture(cur->base_color_texture));
    } else if (key == "map_ke") {
      FX_RETURN_IF_ERROR(texture(cur->emissive_texture));
      if (cur->emissive_texture.image >= 0 && cur->emissive == std::array<float, 3>{0, 0, 0})
        cur->emissive = {1, 1, 1};  // the map is the emission (glTF multiplies it by the factor)
    } else if (key == "map_bump" || key == "bump" || key == "norm") {
      FX_RETURN_IF_ERROR(texture(cur->normal_texture));
    }
  }
  return lib;
}

Result<MtlLibrary> read_mtl(const std::filesystem::path& path, std::vector<std::string>* notes) {
  FX_ASSIGN_OR_RETURN(std::string text, read_file(path));
  const std::filesystem::path folder = path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
  return parse_mtl(text, path.string(), folder, notes);
}

}  // namespace facexfer::io
