// Materials and their textures through the readers and the glTF writer: an OBJ's MTL library
// (tests/data/materials: two materials in three runs, PNG colour maps, one through a Windows
// path with options), what a glTF file's materials become, and what is left out with a note
// instead of failing the read.
#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <tuple>

#include "host/core/file_util.h"
#include "host/io/gltf.h"
#include "host/io/mtl.h"
#include "host/io/obj.h"
#include "host/io/texture.h"
#include "tests/common/test_data.h"
#include "tests/io/io_test_util.h"

namespace facexfer {
namespace {

namespace fs = std::filesystem;
using testing::error_mentions;
using testing::write_text;

fs::path materials_dir() { return testing::source_dir() / "tests/data/materials"; }

std::string file_bytes(const fs::path& p) {
  auto b = io::read_file(p);
  EXPECT_TRUE(b.ok()) << b.status().message();
  return b.ok() ? *b : std::string();
}

bool mentions(const std::vector<std::string>& notes, const std::string& part) {
  for (const std::string& n : notes)
    if (n.find(part) != std::string::npos) return true;
  return false;
}

std::string joined(const std::vector<std::string>& notes) {
  std::string s;
  for (const std::string& n : notes) s += n + "\n";
  return s;
}

// Each triangle as (its corners' positions, sorted, and its material's name): what must survive
// a write and a read whatever order the triangles come back in.
std::multiset<std::tuple<std::vector<float>, std::string>> triangles_with_materials(const Mesh& m) {
  std::multiset<std::tuple<std::vector<float>, std::string>> out;
  for (Eigen::Index t = 0; t < m.F.rows(); ++t) {
    std::vector<std::array<float, 3>> corners;
    for (int c = 0; c < 3; ++c) corners.push_back({m.V(m.F(t, c), 0), m.V(m.F(t, c), 1), m.V(m.F(t, c), 2)});
    std::sort(corners.begin(), corners.end());
    std::vector<float> flat;
    for (const auto& c : corners) flat.insert(flat.end(), c.begin(), c.end());
    const int32_t k = m.face_material.empty() ? -1 : m.face_material[size_t(t)];
    out.emplace(flat, k >= 0 ? m.materials[size_t(k)].name : "");
  }
  return out;
}

TEST(ioMaterials, ObjMtlReadsColoursTexturesAndRuns) {
  std::vector<std::string> notes;
  auto m = io::read_obj(materials_dir() / "two_materials.obj", &notes);
  ASSERT_TRUE(m.ok()) << m.status().message();
  EXPECT_TRUE(notes.empty()) << joined(notes);
  ASSERT_TRUE(m->has_materials());
  ASSERT_EQ(m->materials.size(), 2u);
  const Material& skin = m->materials[0];
  const Material& eyes = m->materials[1];
  EXPECT_EQ(skin.name, "skin");
  EXPECT_FLOAT_EQ(skin.base_color[0], 0.8f);
  EXPECT_FLOAT_EQ(skin.base_color[1], 0.6f);
  EXPECT_FLOAT_EQ(skin.base_color[2], 0.5f);
  EXPECT_FLOAT_EQ(skin.roughness, 0.5f);  // Ns 250: 1 - sqrt(250 / 1000)
  EXPECT_FLOAT_EQ(skin.metallic, 0.0f);
  EXPECT_EQ(skin.alpha_mode, "OPAQUE");
  EXPECT_EQ(eyes.name, "eyes");
  EXPECT_FLOAT_EQ(eyes.base_color[3], 0.5f);  // d 0.5
  EXPECT_EQ(eyes.alpha_mode, "BLEND");
  ASSERT_EQ(m->images.size(), 2u);
  ASSERT_GE(skin.base_color_texture.image, 0);
  ASSERT_GE(eyes.base_color_texture.image, 0);  // "-clamp on -bm 1 textures\eyes.png"
  const TextureImage& skin_png = m->images[size_t(skin.base_color_texture.image)];
  const TextureImage& eyes_png = m->images[size_t(eyes.base_color_texture.image)];
  EXPECT_EQ(skin_png.name, "skin.png");
  EXPECT_EQ(skin_png.mime_type, "image/png");
  EXPECT_EQ(skin_png.bytes, file_bytes(materials_dir() / "skin.png"));
  EXPECT_EQ(eyes_png.bytes, file_bytes(materials_dir() / "textures/eyes.png"));
  // Runs: 4 skin quads, 2 eyes quads, 2 skin quads (2 triangles each), in file order.
  std::vector<int32_t> want(8, 0);
  want.insert(want.end(), 4, 1);
  want.insert(want.end(), 4, 0);
  EXPECT_EQ(m->face_material, want);

  // From text without a folder to look in, no library is read: no materials.
  auto text = io::read_file(materials_dir() / "two_materials.obj");
  ASSERT_TRUE(text.ok());
  auto plain = io::parse_obj(*text, "two_materials.obj");
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  EXPECT_TRUE(plain->materials.empty());
  EXPECT_TRUE(plain->face_material.empty());
}

// write_gltf -> read_gltf: one primitive per material (the skin's two runs become one), the
// materials and their image bytes as they were, every triangle with its material, the quads
// and the landmarks (on triangles, renumbered with the grouping) at their places.
TEST(ioMaterials, GltfKeepsMaterialsTexturesAndEachTrianglesMaterial) {
  auto m = io::read_obj(materials_dir() / "two_materials.obj");
  ASSERT_TRUE(m.ok()) << m.status().message();
  Rig rig;
  rig.neutral = *m;
  rig.names = {"lift"};
  MatrixX3f lift = MatrixX3f::Zero(m->num_vertices(), 3);
  lift.col(2).setConstant(0.25f);
  rig.deltas = {lift};
  for (int k = 0; k < kNumLandmarks; ++k) {
    SurfacePoint p;
    p.triangle = k % 16;
    p.bary = Eigen::Vector3f(0.2f, 0.3f, 0.5f);
    rig.landmarks.points.push_back(p);
  }
  const MatrixX3f landmarks_before = landmark_positions(rig.neutral, rig.landmarks);

  for (const bool binary : {false, true}) {
    SCOPED_TRACE(binary ? "GLB" : "glTF JSON");
    auto bytes = io::encode_gltf(rig, binary, "two.glb");
    ASSERT_TRUE(bytes.ok()) << bytes.status().message();
    if (!binary) {
      const nlohmann::json doc = nlohmann::json::parse(*bytes);
      const auto& prims = doc["meshes"][0]["primitives"];
      ASSERT_EQ(prims.size(), 2u);
      EXPECT_EQ(prims[0]["attributes"], prims[1]["attributes"]);  // one vertex array
      EXPECT_EQ(prims[0]["targets"], prims[1]["targets"]);
      EXPECT_EQ(doc["materials"][prims[0]["material"].get<int>()]["name"], "skin");
      EXPECT_EQ(doc["materials"][prims[1]["material"].get<int>()]["name"], "eyes");
      EXPECT_EQ(doc["images"].size(), 2u);
      EXPECT_EQ(doc["images"][0]["mimeType"], "image/png");
    }
    auto back = io::decode_gltf(*bytes, "two.glb", ".");
    ASSERT_TRUE(back.ok()) << back.status().message();
    const Mesh& b = back->neutral;
    ASSERT_EQ(b.num_vertices(), m->num_vertices());
    EXPECT_EQ(b.V, m->V);
    ASSERT_EQ(b.materials.size(), 2u);
    for (size_t k = 0; k < 2; ++k) {
      const Material& x = m->materials[k];
      const Material& y = b.materials[k];
      EXPECT_EQ(y.name, x.name);
      EXPECT_EQ(y.base_color, x.base_color);
      EXPECT_FLOAT_EQ(y.metallic, x.metallic);
      EXPECT_FLOAT_EQ(y.roughness, x.roughness);
      EXPECT_EQ(y.alpha_mode, x.alpha_mode);
      ASSERT_GE(y.base_color_texture.image, 0);
      EXPECT_EQ(b.images[size_t(y.base_color_texture.image)].bytes,
                m->images[size_t(x.base_color_texture.image)].bytes);
      EXPECT_EQ(b.images[size_t(y.base_color_texture.image)].mime_type, "image/png");
    }
    EXPECT_EQ(triangles_with_materials(b), triangles_with_materials(*m));
    // Grouped: the 12 skin triangles first, then the 4 eyes triangles.
    std::vector<int32_t> want(12, 0);
    want.insert(want.end(), 4, 1);
    EXPECT_EQ(b.face_material, want);
    EXPECT_EQ(b.polygon_sizes, std::vector<int32_t>(8, 4));  // the quads, whole
    ASSERT_EQ(back->landmarks.points.size(), size_t(kNumLandmarks));
    EXPECT_TRUE(landmark_positions(b, back->landmarks).isApprox(landmarks_before, 1e-6f));
    ASSERT_EQ(back->num_shapes(), 1u);
    EXPECT_EQ(back->deltas[0], lift);
  }

  // A mesh without materials is still one primitive without one.
  Rig bare = rig;
  bare.neutral.materials.clear();
  bare.neutral.face_material.clear();
  bare.neutral.images.clear();
  auto bytes = io::encode_gltf(bare, false, "bare.gltf");
  ASSERT_TRUE(bytes.ok()) << bytes.status().message();
  const nlohmann::json doc = nlohmann::json::parse(*bytes);
  EXPECT_EQ(doc["meshes"][0]["primitives"].size(), 1u);
  EXPECT_FALSE(doc["meshes"][0]["primitives"][0].contains("material"));
  EXPECT_FALSE(doc.contains("images"));
}

// What the readers cannot use is a note, not an error; a malformed library is an error naming
// its line.
TEST(ioMaterials, WhatCannotBeReadIsLeftOutWithANote) {
  const fs::path dir = testing::temp_dir("materials-notes");
  const std::string grid = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n";
  {  // a library that is not there: no materials, a note naming it
    write_text(dir / "a.obj", "mtllib gone.mtl\n" + grid + "usemtl skin\nf 1/1 2/2 3/3\n");
    std::vector<std::string> notes;
    auto m = io::read_obj(dir / "a.obj", &notes);
    ASSERT_TRUE(m.ok()) << m.status().message();
    EXPECT_TRUE(m->materials.empty());
    EXPECT_TRUE(mentions(notes, "material library 'gone.mtl' is left out")) << joined(notes);
  }
  {  // a texture that is missing, one that is not a PNG or JPEG, a name no library defines
    write_text(dir / "b.mtl", "newmtl skin\nKd 1 0 0\nmap_Kd missing.png\nmap_Bump bump.tga\n");
    write_text(dir / "bump.tga", std::string("\0\0\2\0\0\0\0\0", 8));
    write_text(dir / "b.obj", "mtllib b.mtl\n" + grid + "usemtl skin\nf 1/1 2/2 3/3\nusemtl teeth\nf 1/1 3/3 2/2\n");
    std::vector<std::string> notes;
    auto m = io::read_obj(dir / "b.obj", &notes);
    ASSERT_TRUE(m.ok()) << m.status().message();
    ASSERT_EQ(m->materials.size(), 2u);
    EXPECT_FLOAT_EQ(m->materials[0].base_color[1], 0.0f);  // Kd kept
    EXPECT_TRUE(m->materials[0].base_color_texture.empty());
    EXPECT_TRUE(m->materials[0].normal_texture.empty());
    EXPECT_TRUE(m->images.empty());
    EXPECT_EQ(m->materials[1].name, "teeth");
    EXPECT_EQ(m->face_material, (std::vector<int32_t>{0, 1}));
    EXPECT_TRUE(mentions(notes, "missing.png")) << joined(notes);
    EXPECT_TRUE(mentions(notes, "bump.tga: not a PNG or JPEG image (it looks like a TGA file)")) << joined(notes);
    EXPECT_TRUE(mentions(notes, "no material library defines teeth")) << joined(notes);
  }
  {  // a malformed number: an error with the library's name and line
    write_text(dir / "c.mtl", "newmtl skin\nKd 1 zero 0\n");
    write_text(dir / "c.obj", "mtllib c.mtl\n" + grid + "usemtl skin\nf 1/1 2/2 3/3\n");
    auto direct = io::read_mtl(dir / "c.mtl");
    EXPECT_TRUE(error_mentions(direct.status(), {"c.mtl:2", "'zero' is not a number"}));
    std::vector<std::string> notes;  // through the OBJ: the library is left out, with why
    auto m = io::read_obj(dir / "c.obj", &notes);
    ASSERT_TRUE(m.ok()) << m.status().message();
    EXPECT_TRUE(m->materials.empty());
    EXPECT_TRUE(mentions(notes, "c.mtl:2: 'zero' is not a number")) << joined(notes);
  }
  {  // glTF: a texture through TEXCOORD_1 and an extension naming a texture are notes; an
     // extension of factors only is kept and written back
    const std::string json = R"({"asset": {"version": "2.0"},
      "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}],
      "bufferViews": [{"buffer": 0, "byteLength": 36}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}],
      "images": [{"uri": "not-there.png"}], "textures": [{"source": 0}],
      "materials": [{"name": "skin", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 1},
                                                              "baseColorFactor": [0.5, 0.5, 0.5, 1]},
                     "normalTexture": {"index": 0},
                     "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 2},
                                    "KHR_materials_clearcoat": {"clearcoatFactor": 1, "clearcoatTexture": {"index": 0}}}}],
      "extensionsUsed": ["KHR_materials_emissive_strength", "KHR_materials_clearcoat"],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "material": 0}]}]})";
    std::vector<std::string> notes;
    auto rig = io::decode_gltf(json, "x.gltf", dir, {}, &notes);
    ASSERT_TRUE(rig.ok()) << rig.status().message();
    ASSERT_EQ(rig->neutral.materials.size(), 1u);
    EXPECT_FLOAT_EQ(rig->neutral.materials[0].base_color[0], 0.5f);
    EXPECT_TRUE(rig->neutral.materials[0].base_color_texture.empty());
    EXPECT_TRUE(rig->neutral.materials[0].normal_texture.empty());
    EXPECT_TRUE(mentions(notes, "x.gltf: material 'skin''s base colour reads UV set 1")) << joined(notes);
    EXPECT_TRUE(mentions(notes, "its image 'not-there.png' could not be read")) << joined(notes);
    EXPECT_TRUE(mentions(notes, "its extensions with textures (KHR_materials_clearcoat) are left out")) << joined(notes);
    EXPECT_FALSE(mentions(notes, "KHR_materials_emissive_strength")) << joined(notes);
    const nlohmann::json kept = nlohmann::json::parse(rig->neutral.materials[0].gltf_extensions);
    EXPECT_EQ(kept, nlohmann::json::parse(R"({"KHR_materials_emissive_strength": {"emissiveStrength": 2}})"));
    auto bytes = io::encode_gltf(*rig, false, "again.gltf");
    ASSERT_TRUE(bytes.ok()) << bytes.status().message();
    const nlohmann::json doc = nlohmann::json::parse(*bytes);
    EXPECT_EQ(doc["extensionsUsed"], nlohmann::json::parse(R"(["KHR_materials_emissive_strength"])"));
    EXPECT_EQ(doc["materials"][0]["extensions"], kept);
  }
}

// write_obj -> read_obj: the library and images beside the OBJ give back the materials (the
// roughness through Ns), their image bytes and each triangle's material; triangles without a
// material come back as "none"; a second image of the same name gets its own file.
TEST(ioMaterials, ObjWritesItsMaterialLibraryAndImages) {
  auto m = io::read_obj(materials_dir() / "two_materials.obj");
  ASSERT_TRUE(m.ok()) << m.status().message();
  Mesh mesh = *m;
  mesh.face_material[14] = mesh.face_material[15] = -1;  // the last quad
  TextureImage other = mesh.images[1];
  other.name = "skin.png";  // the same name as image 0, other bytes
  other.bytes += std::string(4, '\0');
  mesh.images[1] = other;
  const fs::path dir = testing::temp_dir("materials-obj");
  ASSERT_TRUE(io::write_obj(mesh, dir / "grid.obj").ok());
  EXPECT_TRUE(fs::exists(dir / "grid.mtl"));
  EXPECT_EQ(file_bytes(dir / "skin.png"), mesh.images[0].bytes);
  EXPECT_EQ(file_bytes(dir / "grid_1.png"), other.bytes);
  std::vector<std::string> notes;
  auto back = io::read_obj(dir / "grid.obj", &notes);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_TRUE(notes.empty()) << joined(notes);
  EXPECT_EQ(back->V, mesh.V);
  EXPECT_EQ(back->F, mesh.F);
  ASSERT_EQ(back->materials.size(), 3u);
  EXPECT_EQ(back->materials[2].name, "none");
  for (size_t k = 0; k < 2; ++k) {
    const Material& x = mesh.materials[k];
    const Material& y = back->materials[k];
    EXPECT_EQ(y.name, x.name);
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(y.base_color[size_t(c)], x.base_color[size_t(c)], 1e-6);
    EXPECT_NEAR(y.roughness, x.roughness, 1e-5);
    EXPECT_EQ(y.alpha_mode, x.alpha_mode);
    ASSERT_GE(y.base_color_texture.image, 0);
    EXPECT_EQ(back->images[size_t(y.base_color_texture.image)].bytes, mesh.images[size_t(x.base_color_texture.image)].bytes);
  }
  std::vector<int32_t> want = mesh.face_material;
  want[14] = want[15] = 2;
  EXPECT_EQ(back->face_material, want);
}

TEST(ioMaterials, ATextureIsGivenOnlyToAMeshWithUvsAndNoMaterials) {
  const fs::path dir = testing::temp_dir("materials-texture");
  auto png = io::read_texture_image(materials_dir() / "skin.png");
  ASSERT_TRUE(png.ok()) << png.status().message();
  EXPECT_EQ(png->mime_type, "image/png");
  write_text(dir / "notes.txt", "hello");
  EXPECT_TRUE(error_mentions(io::read_texture_image(dir / "notes.txt").status(), {"notes.txt", "not a PNG or JPEG"}));
  EXPECT_TRUE(error_mentions(io::read_texture_image(dir / "gone.jpg").status(), {"gone.jpg"}));

  auto textured = io::read_obj(materials_dir() / "two_materials.obj");
  ASSERT_TRUE(textured.ok());
  Mesh with = *textured;
  EXPECT_TRUE(error_mentions(io::attach_base_color_texture(with, *png, "skin", "two_materials.obj"),
                             {"two_materials.obj", "materials of its own (skin, eyes)"}));
  Mesh bare = *textured;
  bare.materials.clear();
  bare.face_material.clear();
  bare.images.clear();
  Mesh no_uv = bare;
  no_uv.UV.resize(0, 2);
  no_uv.FUV.resize(0, 3);
  EXPECT_TRUE(error_mentions(io::attach_base_color_texture(no_uv, *png, "skin", "flat.obj"), {"flat.obj", "no texture coordinates"}));
  ASSERT_TRUE(io::attach_base_color_texture(bare, *png, "skin", "grid.obj").ok());
  ASSERT_TRUE(bare.has_materials());
  EXPECT_EQ(bare.face_material, std::vector<int32_t>(16, 0));
  EXPECT_EQ(bare.images[0].bytes, png->bytes);
  EXPECT_TRUE(validate_mesh(bare, "grid").ok());
}

}  // namespace
}  // namespace facexfer
