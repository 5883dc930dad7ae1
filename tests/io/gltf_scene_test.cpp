// io::write_gltf_scene: a glTF target written back whole, with new morph targets on the meshes
// it was read from, everything else as it was (tests/common/skinned_character.h).
#include <gtest/gtest.h>

#include "host/io/gltf.h"
#include "host/io/rig.h"
#include "tests/common/skinned_character.h"
#include "tests/common/test_data.h"

namespace facexfer {
namespace {

namespace fs = std::filesystem;

tinygltf::Model load(const fs::path& p) {
  tinygltf::Model m;
  EXPECT_TRUE(io::load_gltf_model(p, m).ok()) << p;
  return m;
}

std::vector<double> accessor(const tinygltf::Model& m, int index, int n) {
  std::vector<double> out;
  EXPECT_TRUE(io::read_gltf_accessor(m, index, n, out, "accessor").ok());
  return out;
}

// Two shapes on the face read from `path`: one moves every vertex, one a few.
Rig with_shapes(Rig rig) {
  const Eigen::RowVector3f c = rig.neutral.V.colwise().mean();
  rig.names = {"grow", "poke"};
  rig.deltas = {0.01f * (rig.neutral.V.rowwise() - c), MatrixX3f::Zero(rig.neutral.num_vertices(), 3)};
  for (Eigen::Index v = 0; v < rig.neutral.num_vertices(); v += 97) rig.deltas[1].row(v) = Eigen::RowVector3f(0.1f, 0.2f, 0.3f);
  return rig;
}

TEST(ioGltfScene, ASkinnedCharacterComesBackWholeWithTheMorphTargetsOnItsHead) {
  auto face = io::load_rig(testing::data_path("lee-perry-smith/LeePerrySmith.obj"));
  ASSERT_TRUE(face.ok()) << face.status().message();
  const fs::path dir = testing::temp_dir("gltf-scene");
  for (bool turned : {false, true}) {
    const fs::path in = dir / (turned ? "turned.glb" : "skinned.glb"), out = dir / (turned ? "turned_out.glb" : "skinned_out.glb");
    ASSERT_EQ(testing::write_skinned_character(*face, in, turned), "");
    io::GltfOrigin origin;
    auto head = io::read_gltf(in, {"head"}, nullptr, &origin);
    ASSERT_TRUE(head.ok()) << head.status().message();
    EXPECT_EQ(head->neutral.num_vertices(), face->neutral.num_vertices());  // its seam map read
    EXPECT_EQ(origin.skins, turned ? 0 : 1);
    EXPECT_EQ(origin.left_out, 1);  // the body
    ASSERT_EQ(origin.blocks.size(), 1u);
    const Rig shaped = with_shapes(*head);
    io::GltfSceneStats stats;
    ASSERT_TRUE(io::write_gltf_scene(in, origin, shaped, out, {}, &stats).ok());
    EXPECT_EQ(stats.meshes, 1);

    const tinygltf::Model a = load(in), b = load(out);
    ASSERT_EQ(b.nodes.size(), a.nodes.size());
    for (size_t n = 0; n < a.nodes.size(); ++n) {
      EXPECT_EQ(b.nodes[n].name, a.nodes[n].name);
      EXPECT_EQ(b.nodes[n].children, a.nodes[n].children);
      EXPECT_EQ(b.nodes[n].skin, a.nodes[n].skin);
      EXPECT_EQ(b.nodes[n].rotation, a.nodes[n].rotation);
    }
    EXPECT_EQ(b.skins.size(), a.skins.size());
    ASSERT_EQ(b.animations.size(), 1u);  // the neck's turn, kept
    EXPECT_EQ(b.animations[0].channels[0].target_path, "rotation");
    const tinygltf::Primitive &pa = a.meshes[0].primitives[0], &pb = b.meshes[0].primitives[0];
    for (const char* attr : {"POSITION", "TEXCOORD_0", "JOINTS_0", "WEIGHTS_0"}) {
      if (!pa.attributes.count(attr)) continue;
      EXPECT_EQ(accessor(b, pb.attributes.at(attr), attr[0] == 'J' || attr[0] == 'W' ? 4 : attr[0] == 'T' ? 2 : 3),
                accessor(a, pa.attributes.at(attr), attr[0] == 'J' || attr[0] == 'W' ? 4 : attr[0] == 'T' ? 2 : 3))
          << attr;
    }
    EXPECT_EQ(pb.targets.size(), 2u);
    EXPECT_EQ(b.meshes[0].weights.size(), 2u);
    EXPECT_TRUE(b.meshes[1].primitives[0].targets.empty());  // the body: no morphs
    EXPECT_EQ(io::gltf_target_names(b.meshes[0]), shaped.names);
    // Read back, the head's morphs are the shapes written (turned back into the head's frame
    // for the file and out again on reading).
    auto back = io::read_gltf(out, {"head"});
    ASSERT_TRUE(back.ok()) << back.status().message();
    ASSERT_EQ(back->deltas.size(), 2u);
    for (size_t k = 0; k < 2; ++k) {
      const double scale = shaped.deltas[k].cwiseAbs().maxCoeff();
      EXPECT_LT((back->deltas[k] - shaped.deltas[k]).cwiseAbs().maxCoeff(), (turned ? 1e-6 : 0.0) * scale + 1e-12)
          << k << (turned ? " turned" : "");
    }
    // A rig that is not the one read is refused, and nothing is written.
    Rig other = shaped;
    other.neutral.V.conservativeResize(10, 3);
    other.neutral.F.resize(0, 3);
    for (MatrixX3f& d : other.deltas) d.conservativeResize(10, 3);
    const fs::path bad = dir / "bad.glb";
    const Status s = io::write_gltf_scene(in, origin, other, bad);
    EXPECT_FALSE(s.ok());
    EXPECT_NE(s.message().find("is not the one read from this file"), std::string::npos) << s.message();
    EXPECT_FALSE(fs::exists(bad));
  }
}

TEST(ioGltfScene, AMaterialGivenGoesOnlyOntoPrimitivesWithoutOneAndWithUvs) {
  // material_from (transfer --texture): the head, without a material, takes it; a head without
  // UVs, or one whose primitive has a material, is an error and nothing is written.
  auto face = io::load_rig(testing::data_path("lee-perry-smith/LeePerrySmith.obj"));
  ASSERT_TRUE(face.ok()) << face.status().message();
  const fs::path dir = testing::temp_dir("gltf-scene-material");
  Mesh textured;
  textured.images.push_back({"skin.png", "image/png", std::string("\x89PNG\r\n\x1a\n", 8) + "pixels"});
  Material mat;
  mat.name = "skin";
  mat.base_color_texture.image = 0;
  textured.materials.push_back(mat);
  for (bool uvs : {true, false}) {
    Rig f = *face;
    if (!uvs) {
      f.neutral.UV.resize(0, 2);
      f.neutral.FUV.resize(0, 3);
    }
    const fs::path in = dir / (uvs ? "uv.glb" : "no_uv.glb"), out = dir / (uvs ? "uv_out.glb" : "no_uv_out.glb");
    ASSERT_EQ(testing::write_skinned_character(f, in), "");
    io::GltfOrigin origin;
    auto head = io::read_gltf(in, {"head"}, nullptr, &origin);
    ASSERT_TRUE(head.ok()) << head.status().message();
    const Status s = io::write_gltf_scene(in, origin, with_shapes(*head), out, {}, nullptr, nullptr, {}, &textured);
    if (!uvs) {
      ASSERT_FALSE(s.ok());
      EXPECT_NE(s.message().find("mesh 0 ('head') primitive 0 has no texture coordinates (TEXCOORD_0)"), std::string::npos)
          << s.message();
      EXPECT_FALSE(fs::exists(out));
      continue;
    }
    ASSERT_TRUE(s.ok()) << s.message();
    const tinygltf::Model b = load(out);
    ASSERT_GE(b.meshes[0].primitives[0].material, 0);
    EXPECT_EQ(b.materials[size_t(b.meshes[0].primitives[0].material)].name, "skin");
    EXPECT_EQ(b.meshes[1].primitives[0].material, -1);  // the body, not read
    ASSERT_EQ(b.images.size(), 1u);
    EXPECT_EQ(b.images[0].mimeType, "image/png");
    // Written again onto its own output with the material: the head has one now.
    io::GltfOrigin again;
    auto head2 = io::read_gltf(out, {"head"}, nullptr, &again);
    ASSERT_TRUE(head2.ok()) << head2.status().message();
    const Status twice = io::write_gltf_scene(out, again, with_shapes(*head2), dir / "twice.glb", {}, nullptr, nullptr, {}, &textured);
    ASSERT_FALSE(twice.ok());
    EXPECT_NE(twice.message().find("has a material of its own"), std::string::npos) << twice.message();
    EXPECT_FALSE(fs::exists(dir / "twice.glb"));
  }
}

TEST(ioGltfScene, AMeshsOwnMorphTargetsStayFirstWithTheirWeightsAndAnimations) {
  // The head has a morph target of its own ("smirk"), default weight 0.25, node weight 0.5 and an
  // animation of it (tests/common/skinned_character.h).
  auto face = io::load_rig(testing::data_path("lee-perry-smith/LeePerrySmith.obj"));
  ASSERT_TRUE(face.ok()) << face.status().message();
  const fs::path dir = testing::temp_dir("gltf-scene-own");
  for (bool turned : {false, true}) {
    const fs::path in = dir / (turned ? "turned.glb" : "skinned.glb");
    ASSERT_EQ(testing::write_skinned_character(*face, in, turned, /*own_morph=*/true), "");
    io::GltfOrigin origin;
    auto head = io::read_gltf(in, {"head"}, nullptr, &origin);
    ASSERT_TRUE(head.ok()) << head.status().message();
    ASSERT_EQ(head->names, std::vector<std::string>{"smirk"});
    // Kept: its own target first, by name, then the new ones.
    const Rig fresh = with_shapes(*head);
    Rig kept = fresh;
    kept.names.insert(kept.names.begin(), "smirk");
    kept.deltas.insert(kept.deltas.begin(), head->deltas[0]);
    const fs::path out = dir / (turned ? "turned_kept.glb" : "kept.glb");
    io::GltfSceneStats stats;
    ASSERT_TRUE(io::write_gltf_scene(in, origin, kept, out, {}, &stats).ok());
    EXPECT_EQ(stats.padded_channels, 1);
    EXPECT_EQ(stats.dropped_channels, 0);
    const tinygltf::Model b = load(out);
    EXPECT_EQ(io::gltf_target_names(b.meshes[0]), kept.names);
    EXPECT_EQ(b.meshes[0].weights, (std::vector<double>{0.25, 0, 0}));
    EXPECT_EQ(b.nodes[0].weights, (std::vector<double>{0.5, 0, 0}));
    ASSERT_EQ(b.animations.size(), 2u);  // the neck's turn and the smirk
    const tinygltf::Animation& smirk = b.animations[1];
    ASSERT_EQ(smirk.channels.size(), 1u);
    EXPECT_EQ(smirk.channels[0].target_path, "weights");
    EXPECT_EQ(smirk.channels[0].target_node, 0);
    ASSERT_EQ(smirk.samplers.size(), 1u);
    EXPECT_EQ(accessor(b, smirk.samplers[0].input, 1), (std::vector<double>{0, 1}));
    EXPECT_EQ(accessor(b, smirk.samplers[0].output, 1), (std::vector<double>{0, 0, 0, 1, 0, 0}));  // 2 keys x 3 targets
    auto back = io::read_gltf(out, {"head"});
    ASSERT_TRUE(back.ok()) << back.status().message();
    ASSERT_EQ(back->deltas.size(), 3u);
    for (size_t k = 0; k < 3; ++k) {
      const double scale = kept.deltas[k].cwiseAbs().maxCoeff();
      EXPECT_LT((back->deltas[k] - kept.deltas[k]).cwiseAbs().maxCoeff(), (turned ? 1e-6 : 0.0) * scale + 1e-12) << k;
    }
    // Not kept (the new shapes alone): the smirk's weights and animation go with it.
    const fs::path alone = dir / (turned ? "turned_alone.glb" : "alone.glb");
    ASSERT_TRUE(io::write_gltf_scene(in, origin, fresh, alone, {}, &stats).ok());
    EXPECT_EQ(stats.padded_channels, 0);
    EXPECT_EQ(stats.dropped_channels, 1);
    const tinygltf::Model c = load(alone);
    EXPECT_EQ(io::gltf_target_names(c.meshes[0]), fresh.names);
    EXPECT_EQ(c.meshes[0].weights, (std::vector<double>{0, 0}));
    EXPECT_TRUE(c.nodes[0].weights.empty());
    ASSERT_EQ(c.animations.size(), 1u);
    EXPECT_EQ(c.animations[0].name, "nod");
  }
}

TEST(ioGltfScene, WrittenAgainOntoItsOwnOutputTheFileDoesNotGrow) {
  // The targets a write replaces go with their bytes: a transfer onto its own output gives a
  // file of the same size, not one that carries every earlier run's targets.
  auto face = io::load_rig(testing::data_path("lee-perry-smith/LeePerrySmith.obj"));
  ASSERT_TRUE(face.ok()) << face.status().message();
  const fs::path dir = testing::temp_dir("gltf-scene-again");
  fs::path in = dir / "character.glb";
  ASSERT_EQ(testing::write_skinned_character(*face, in, false, /*own_morph=*/true), "");
  std::vector<uintmax_t> sizes;
  for (int run = 0; run < 3; ++run) {
    io::GltfOrigin origin;
    auto head = io::read_gltf(in, {"head"}, nullptr, &origin);
    ASSERT_TRUE(head.ok()) << head.status().message();
    Rig shaped = with_shapes(*head);
    shaped.names[1] = "poke" + std::to_string(run);  // a new name each run: the last run's targets are replaced
    const fs::path out = dir / ("run" + std::to_string(run) + ".glb");
    ASSERT_TRUE(io::write_gltf_scene(in, origin, shaped, out).ok());
    sizes.push_back(fs::file_size(out));
    // Every accessor is used by something.
    const tinygltf::Model m = load(out);
    std::vector<int> used(m.accessors.size(), 0);
    for (const tinygltf::Mesh& mesh : m.meshes)
      for (const tinygltf::Primitive& p : mesh.primitives) {
        for (const auto& [k, a] : p.attributes) used[size_t(a)] = 1;
        if (p.indices >= 0) used[size_t(p.indices)] = 1;
        for (const auto& t : p.targets)
          for (const auto& [k, a] : t) used[size_t(a)] = 1;
      }
    for (const tinygltf::Skin& sk : m.skins)
      if (sk.inverseBindMatrices >= 0) used[size_t(sk.inverseBindMatrices)] = 1;
    for (const tinygltf::Animation& an : m.animations)
      for (const tinygltf::AnimationSampler& sa : an.samplers) used[size_t(sa.input)] = used[size_t(sa.output)] = 1;
    EXPECT_EQ(std::count(used.begin(), used.end(), 0), 0) << "run " << run;
    // And reads back with its attributes, skin and morphs.
    auto back = io::read_gltf(out, {"head"});
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_EQ(back->neutral.V, head->neutral.V);
    ASSERT_EQ(back->deltas.size(), shaped.deltas.size());
    for (size_t k = 0; k < shaped.deltas.size(); ++k) EXPECT_EQ(back->deltas[k], shaped.deltas[k]) << k;
    EXPECT_EQ(m.skins.size(), 1u);
    in = out;
  }
  EXPECT_EQ(sizes[1], sizes[0]);
  EXPECT_EQ(sizes[2], sizes[0]);
}

TEST(ioGltfScene, VertexCopiesJoinTheMeshIndexedOrNot) {
  // Six vertices drawn by two primitives: A, two triangles without indices (its vertices in order)
  // or with them; B, one triangle (1, 3, 4) with indices. The rig written back has a copy of
  // vertex 3 that B's triangle takes (as transfer::cut_mouth makes them), which A does not use.
  const fs::path dir = testing::temp_dir("gltf-scene-copies");
  for (bool indexed : {false, true}) {
    tinygltf::Model model;
    model.asset.version = "2.0";
    model.buffers.resize(1);
    const std::vector<float> p = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    tinygltf::Accessor pos;
    pos.bufferView = io::append_gltf_buffer_view(model, p.data(), p.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER);
    pos.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    pos.type = TINYGLTF_TYPE_VEC3;
    pos.count = 6;
    pos.minValues = {0, 0, 0};
    pos.maxValues = {1, 1, 0};
    model.accessors.push_back(pos);
    auto indices = [&](const std::vector<uint16_t>& idx) {
      tinygltf::Accessor ia;
      ia.bufferView = io::append_gltf_buffer_view(model, idx.data(), idx.size() * 2, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
      ia.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
      ia.type = TINYGLTF_TYPE_SCALAR;
      ia.count = idx.size();
      model.accessors.push_back(ia);
      return static_cast<int>(model.accessors.size()) - 1;
    };
    tinygltf::Primitive a, b;
    a.attributes["POSITION"] = b.attributes["POSITION"] = 0;
    a.mode = b.mode = TINYGLTF_MODE_TRIANGLES;
    if (indexed) a.indices = indices({0, 1, 2, 3, 4, 5});
    b.indices = indices({1, 3, 4});
    tinygltf::Mesh mesh;
    mesh.primitives = {a, b};
    model.meshes.push_back(mesh);
    tinygltf::Node node;
    node.mesh = 0;
    model.nodes.push_back(node);
    model.scenes.push_back({});
    model.scenes[0].nodes = {0};
    model.defaultScene = 0;
    const fs::path in = dir / (indexed ? "indexed.glb" : "plain.glb"), out = dir / (indexed ? "indexed_out.glb" : "plain_out.glb");
    tinygltf::TinyGLTF writer;
    ASSERT_TRUE(writer.WriteGltfSceneToFile(&model, in.string(), true, true, false, true));
    io::GltfOrigin origin;
    auto rig = io::read_gltf(in, {}, nullptr, &origin);
    ASSERT_TRUE(rig.ok()) << rig.status().message();
    ASSERT_EQ(rig->neutral.num_vertices(), 6);
    ASSERT_EQ(rig->neutral.num_faces(), 3);
    Rig cut = *rig;
    cut.neutral.V.conservativeResize(7, 3);
    cut.neutral.V.row(6) = cut.neutral.V.row(3);
    for (int c = 0; c < 3; ++c)
      if (cut.neutral.F(2, c) == 3) cut.neutral.F(2, c) = 6;
    cut.names = {"lift"};
    cut.deltas = {MatrixX3f::Zero(7, 3)};
    cut.deltas[0](6, 2) = 0.5f;  // the copy moves, its vertex does not
    ASSERT_TRUE(io::write_gltf_scene(in, origin, cut, out, {}, nullptr, nullptr, {3}).ok());
    const tinygltf::Model m = load(out);
    const tinygltf::Primitive &qa = m.meshes[0].primitives[0], &qb = m.meshes[0].primitives[1];
    EXPECT_EQ(m.accessors[size_t(qa.attributes.at("POSITION"))].count, 7u);
    EXPECT_EQ(qa.attributes.at("POSITION"), qb.attributes.at("POSITION"));
    // A keeps drawing its own two triangles (without indices it would now draw the copy too).
    ASSERT_GE(qa.indices, 0);
    EXPECT_EQ(accessor(m, qa.indices, 1), (std::vector<double>{0, 1, 2, 3, 4, 5}));
    EXPECT_EQ(accessor(m, qb.indices, 1), (std::vector<double>{1, 6, 4}));
    auto back = io::read_gltf(out);
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_EQ(back->neutral.V, cut.neutral.V);
    EXPECT_EQ(back->neutral.F, cut.neutral.F);
    ASSERT_EQ(back->deltas.size(), 1u);
    EXPECT_EQ(back->deltas[0], cut.deltas[0]);
    // A copy of a vertex that is not one of the rig's own is refused, and nothing is written.
    EXPECT_FALSE(io::write_gltf_scene(in, origin, cut, dir / "bad.glb", {}, nullptr, nullptr, {9}).ok());
    EXPECT_FALSE(fs::exists(dir / "bad.glb"));
  }
}

}  // namespace
}  // namespace facexfer
