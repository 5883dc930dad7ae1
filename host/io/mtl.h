// Wavefront MTL material libraries (what an OBJ's mtllib names and its usemtl lines pick),
// converted to glTF 2.0's metallic-roughness materials as Blender's OBJ importer converts them:
//   newmtl NAME           a material
//   Kd r g b              base colour
//   d a  /  Tr t          opacity (Tr = 1 - d); below 1 the alpha mode is BLEND
//   Ns s                  roughness = 1 - sqrt(s / 1000), clamped to [0, 1]
//   Pr r, Pm m            roughness and metallic of the PBR extension (else metallic 0)
//   Ke r g b              emission
//   map_Kd FILE           base colour texture
//   map_Ke FILE           emission texture
//   map_Bump / bump / norm FILE   normal map (its -bm factor is the normal scale)
// A map's options (-s, -o, -clamp, -bm, ...) are read past; -o and -s (a texture moved or
// scaled on the UVs) are left out with a note. Texture files are found relative to the
// library's folder (backslashes read as slashes); one that is missing, or not a PNG or JPEG,
// is left out with a note. Other statements are ignored.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "host/core/status.h"
#include "host/mesh/mesh.h"

namespace facexfer::io {

struct MtlLibrary {
  std::vector<Material> materials;    // in file order; texture slots index `images`
  std::vector<TextureImage> images;   // each texture file once
};

// Parses the library text; `name` stands for the file in messages and notes, textures are read
// from `folder`. Errors ("FILE:LINE: problem"): a malformed number, a statement before the first
// newmtl. `notes`, when given, receives what was left out.
Result<MtlLibrary> parse_mtl(std::string_view text, const std::string& name, const std::filesystem::path& folder,
                             std::vector<std::string>* notes = nullptr);
Result<MtlLibrary> read_mtl(const std::filesystem::path& path, std::vector<std::string>* notes = nullptr);

}  // namespace facexfer::io
