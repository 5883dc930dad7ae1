#include "host/io/texture.h"

#include <cstring>
#include <set>

#include "host/core/file_util.h"

namespace facexfer::io {

std::string image_mime_type(std::string_view b) {
  if (b.size() >= 8 && std::memcmp(b.data(), "\x89PNG\r\n\x1a\n", 8) == 0) return "image/png";
  if (b.size() >= 3 && static_cast<unsigned char>(b[0]) == 0xFF && static_cast<unsigned char>(b[1]) == 0xD8 &&
      static_cast<unsigned char>(b[2]) == 0xFF)
    return "image/jpeg";
  return "";
}

namespace {
// What an image that glTF cannot carry looks like, for the message.
std::string other_format(std::string_view b, const std::string& ext) {
  if (b.size() >= 2 && b[0] == 'B' && b[1] == 'M') return "a BMP";
  if (b.size() >= 4 && (std::memcmp(b.data(), "II*\0", 4) == 0 || std::memcmp(b.data(), "MM\0*", 4) == 0)) return "a TIFF";
  if (b.size() >= 12 && std::memcmp(b.data(), "RIFF", 4) == 0 && std::memcmp(b.data() + 8, "WEBP", 4) == 0) return "a WebP";
  if (b.size() >= 4 && std::memcmp(b.data(), "8BPS", 4) == 0) return "a Photoshop";
  if (b.size() >= 4 && std::memcmp(b.data(), "\x76\x2f\x31\x01", 4) == 0) return "an OpenEXR";
  if (ext == ".tga") return "a TGA";
  if (ext == ".dds") return "a DDS";
  return "";
}
}  // namespace

Result<TextureImage> read_texture_image(const std::filesystem::path& path) {
  FX_ASSIGN_OR_RETURN(std::string bytes, read_file(path));
  TextureImage img;
  img.mime_type = image_mime_type(bytes);
  if (img.mime_type.empty()) {
    const std::string kind = other_format(bytes, lower_extension(path));
    return error(path.string() + ": not a PNG or JPEG image" + (kind.empty() ? "" : " (it looks like " + kind + " file)") +
                 ": glTF carries only these two; convert it first");
  }
  img.name = path.filename().string();
  img.bytes = std::move(bytes);
  return img;
}

const TextureImage* shared_base_color_image(const Mesh& mesh, bool* several) {
  if (several) *several = false;
  if (!mesh.has_materials() || !mesh.has_uv()) return nullptr;
  std::set<int32_t> images;
  for (int32_t k : mesh.face_material) images.insert(k >= 0 ? mesh.materials[size_t(k)].base_color_texture.image : -1);
  if (several) *several = images.size() > 1;
  return images.size() == 1 && *images.begin() >= 0 ? &mesh.images[size_t(*images.begin())] : nullptr;
}

Status attach_base_color_texture(Mesh& mesh, TextureImage image, const std::string& name, const std::string& what) {
  if (!mesh.has_uv())
    return error(what + " has no texture coordinates (UVs), so a texture cannot be laid on it");
  if (!mesh.materials.empty()) {
    std::string names;
    for (const Material& m : mesh.materials) names += (names.empty() ? "" : ", ") + m.name;
    return error(what + " has materials of its own (" + names + "); a texture is given only to a mesh without");
  }
  Material m;
  m.name = name;
  m.metallic = 0.0f;  // a colour map on skin, not metal
  m.base_color_texture.image = static_cast<int32_t>(mesh.images.size());
  mesh.images.push_back(std::move(image));
  mesh.materials.push_back(std::move(m));
  mesh.face_material.assign(static_cast<size_t>(mesh.num_faces()), 0);
  return ok_status();
}

}  // namespace facexfer::io
