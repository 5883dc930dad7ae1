// Texture images for materials (Mesh::images): read as bytes and kept encoded, because glTF
// carries PNG and JPEG as they are and nothing in facexfer draws with them.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "host/core/status.h"
#include "host/mesh/mesh.h"

namespace facexfer::io {

// "image/png" or "image/jpeg" from the bytes' signature (not the file name), else "" (glTF's
// core allows only these two).
std::string image_mime_type(std::string_view bytes);

// The image at `path`, named by its file name. Errors name the file: missing or unreadable, or
// not a PNG or JPEG (what it looks like when known, e.g. a TGA or BMP: convert it first).
Result<TextureImage> read_texture_image(const std::filesystem::path& path);

// The colour map every triangle's material shows, when it is one image and the mesh has UVs (a
// renderer that lays one texture over a whole mesh can use it); else null. `several`, when
// given, says whether the materials show more than one (or some none).
const TextureImage* shared_base_color_image(const Mesh& mesh, bool* several = nullptr);

// Gives `mesh` one material named `name`, for every triangle, whose base colour is `image`
// (a scan's or a rig's colour map that its OBJ does not name). Errors: the mesh has no UVs
// (nothing to map the image with), or it already has materials (the texture would replace
// theirs; the message lists them).
Status attach_base_color_texture(Mesh& mesh, TextureImage image, const std::string& name, const std::string& what);

}  // namespace facexfer::io
