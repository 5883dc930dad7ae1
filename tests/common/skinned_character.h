// A skinned character made from a face, for the tests of a glTF target written back whole
// (io::write_gltf_scene): the face as facexfer writes it (mesh "head"), skinned to one joint
// ("neck", under the root "armature", with an animation turning it), beside a second mesh
// ("body", one triangle) that the transfer leaves alone. With `turned`, the head is not skinned
// but placed by a node that turns and scales it (its morph targets live in its own frame).
#pragma once

#include <tiny_gltf.h>

#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "host/io/gltf.h"

namespace facexfer::testing {

inline std::string write_skinned_character(const Rig& face, const std::filesystem::path& out, bool turned = false) {
  Rig neutral;
  neutral.neutral = face.neutral;
  auto bytes = io::encode_gltf(neutral, true, out.string());
  if (!bytes.ok()) return bytes.status().message();
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  if (!loader.LoadBinaryFromMemory(&model, &err, &warn, reinterpret_cast<const unsigned char*>(bytes->data()),
                                   static_cast<unsigned int>(bytes->size())))
    return "tinygltf: " + err;
  auto floats = [&](const std::vector<float>& v, int type, size_t count, std::vector<double> mn = {},
                    std::vector<double> mx = {}) {
    tinygltf::Accessor a;
    a.bufferView = io::append_gltf_buffer_view(model, v.data(), v.size() * 4);
    a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    a.type = type;
    a.count = count;
    a.minValues = std::move(mn);
    a.maxValues = std::move(mx);
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size()) - 1;
  };
  tinygltf::Primitive& head = model.meshes[0].primitives[0];
  model.meshes[0].name = "head";
  const size_t ng = model.accessors[size_t(head.attributes["POSITION"])].count;
  // The body: one triangle below the head.
  const int body_pos = floats({0, -30, 0, 10, -30, 0, 0, -20, 0}, TINYGLTF_TYPE_VEC3, 3, {0, -30, 0}, {10, -20, 0});
  tinygltf::Mesh body;
  body.name = "body";
  tinygltf::Primitive bp;
  bp.attributes["POSITION"] = body_pos;
  bp.mode = TINYGLTF_MODE_TRIANGLES;
  body.primitives.push_back(bp);
  model.meshes.push_back(body);
  model.nodes[0].name = "head";
  tinygltf::Node body_node;
  body_node.name = "body";
  body_node.mesh = 1;
  model.nodes.push_back(body_node);  // 1
  tinygltf::Node neck;
  neck.name = "neck";
  neck.translation = {0, -5, 0};
  model.nodes.push_back(neck);  // 2
  tinygltf::Node armature;
  armature.name = "armature";
  armature.children = {1, 2};
  model.nodes.push_back(armature);  // 3
  model.scenes[0].nodes = {3, 0};  // a skinned mesh's node at the root (parents would not move it)
  if (turned) {
    model.nodes[0].rotation = {0, 0.38268343, 0, 0.92387953};  // 45 degrees about y
    model.nodes[0].scale = {2, 2, 2};
  } else {
    std::vector<unsigned char> joints(4 * ng, 0);
    tinygltf::Accessor j;
    j.bufferView = io::append_gltf_buffer_view(model, joints.data(), joints.size());
    j.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
    j.type = TINYGLTF_TYPE_VEC4;
    j.count = ng;
    model.accessors.push_back(j);
    head.attributes["JOINTS_0"] = static_cast<int>(model.accessors.size()) - 1;
    std::vector<float> weights(4 * ng, 0.0f);
    for (size_t i = 0; i < ng; ++i) weights[4 * i] = 1.0f;
    head.attributes["WEIGHTS_0"] = floats(weights, TINYGLTF_TYPE_VEC4, ng);
    tinygltf::Skin skin;
    skin.name = "rig";
    skin.joints = {2};
    skin.inverseBindMatrices = floats({1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 5, 0, 1}, TINYGLTF_TYPE_MAT4, 1);
    model.skins.push_back(skin);
    model.nodes[0].skin = 0;
  }
  // An animation that turns the neck (kept as it is).
  tinygltf::Animation anim;
  anim.name = "nod";
  tinygltf::AnimationSampler s;
  s.input = floats({0, 1}, TINYGLTF_TYPE_SCALAR, 2, {0}, {1});
  s.output = floats({0, 0, 0, 1, 0.25881904f, 0, 0, 0.96592583f}, TINYGLTF_TYPE_VEC4, 2);
  s.interpolation = "LINEAR";
  anim.samplers.push_back(s);
  tinygltf::AnimationChannel c;
  c.sampler = 0;
  c.target_node = 2;
  c.target_path = "rotation";
  anim.channels.push_back(c);
  model.animations.push_back(anim);
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToFile(&model, out.string(), true, true, false, true)) return "tinygltf: cannot write";
  return "";
}

}  // namespace facexfer::testing
