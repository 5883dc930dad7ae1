// A skinned character made from a face, for the tests of a glTF target written back whole
// (io::write_gltf_scene): the face as facexfer writes it (mesh "head"), skinned to one joint
// ("neck", under the root "armature", with an animation turning it), beside a second mesh
// ("body", one triangle) that the transfer leaves alone. With `turned`, the head is not skinned
// but placed by a node that turns and scales it (its morph targets live in its own frame). With
// `own_morph`, the head has a morph target of its own ("smirk": every 50th vertex moved, default
// weight 0.25, node weight 0.5) and an animation "smirk" of its weight (keys 0, 1 at 0 s, 1 s).
#pragma once

#include <tiny_gltf.h>

#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "host/io/gltf.h"

namespace facexfer::testing {

inline std::string write_skinned_character(const Rig& face, const std::filesystem::path& out, bool turned = false,
                                           bool own_morph = false) {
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
  model.meshes[0].name = "head";
  const size_t ng = model.accessors[size_t(model.meshes[0].primitives[0].attributes["POSITION"])].count;
  // The body: one triangle below the head.
  const int body_pos = floats({0, -30, 0, 10, -30, 0, 0, -20, 0}, TINYGLTF_TYPE_VEC3, 3, {0, -30, 0}, {10, -20, 0});
  tinygltf::Mesh body;
  body.name = "body";
  tinygltf::Primitive bp;
  bp.attributes["POSITION"] = body_pos;
  bp.mode = TINYGLTF_MODE_TRIANGLES;
  body.primitives.push_back(bp);
  model.meshes.push_back(body);
  tinygltf::Primitive& head = model.meshes[0].primitives[0];  // (after the push_back: it may move the meshes)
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
  // A two-key animation (0 s, 1 s) of one node's `path`.
  auto animate = [&](const std::string& name, int node, const std::string& path, const std::vector<float>& values,
                     int type) {
    tinygltf::Animation anim;
    anim.name = name;
    tinygltf::AnimationSampler s;
    s.input = floats({0, 1}, TINYGLTF_TYPE_SCALAR, 2, {0}, {1});
    s.output = floats(values, type, 2);
    s.interpolation = "LINEAR";
    anim.samplers.push_back(s);
    tinygltf::AnimationChannel c;
    c.sampler = 0;
    c.target_node = node;
    c.target_path = path;
    anim.channels.push_back(c);
    model.animations.push_back(anim);
  };
  // An animation that turns the neck (kept as it is).
  animate("nod", 2, "rotation", {0, 0, 0, 1, 0.25881904f, 0, 0, 0.96592583f}, TINYGLTF_TYPE_VEC4);
  if (own_morph) {
    std::vector<float> d(3 * ng, 0.0f);
    for (size_t i = 0; i < ng; i += 50) {
      d[3 * i] = 0.1f;
      d[3 * i + 1] = -0.2f;
    }
    head.targets.push_back({{"POSITION", floats(d, TINYGLTF_TYPE_VEC3, ng, {0, -0.2, 0}, {0.1, 0, 0})}});
    model.meshes[0].weights = {0.25};
    model.meshes[0].extras = tinygltf::Value(tinygltf::Value::Object{
        {"targetNames", tinygltf::Value(tinygltf::Value::Array{tinygltf::Value(std::string("smirk"))})}});
    model.nodes[0].weights = {0.5};
    animate("smirk", 0, "weights", {0, 1}, TINYGLTF_TYPE_SCALAR);
  }
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToFile(&model, out.string(), true, true, false, true)) return "tinygltf: cannot write";
  return "";
}

}  // namespace facexfer::testing
