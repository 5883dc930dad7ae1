#include "host/transfer/gltf_animation.h"

#include <tiny_gltf.h>

#include <cmath>
#include <cstring>
#include <sstream>

#include "host/core/file_util.h"
#include "host/io/gltf.h"

namespace facexfer::transfer {


Status write_gltf_animation(const Rig& rig, const std::vector<float>& times, const Eigen::MatrixXf& weights,
                            const std::filesystem::path& path, const std::string& name) {
  const std::string what = path.string();
  const std::string ext = io::lower_extension(path);
  if (ext != ".glb" && ext != ".gltf") return error(what + ": an animation is written to .glb or .gltf");
  FX_ASSIGN_OR_RETURN(std::string glb, io::encode_gltf(rig, /*binary=*/true, what));
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  if (!loader.LoadBinaryFromMemory(&model, &err, &warn, reinterpret_cast<const unsigned char*>(glb.data()),
                                   static_cast<unsigned int>(glb.size())))
    return error(what + ": re-reading the encoded rig failed: " + err);
  if (model.buffers.size() != 1 || model.meshes.empty()) return error(what + ": unexpected rig layout");
  int node = -1;
  for (size_t n = 0; n < model.nodes.size(); ++n)
    if (model.nodes[n].mesh == 0) node = static_cast<int>(n);
  if (node < 0) return error(what + ": the rig's mesh has no node");
  FX_RETURN_IF_ERROR(io::add_gltf_morph_animation(model, {node}, {name, times, weights}, rig.num_shapes(), what));

  std::ostringstream os;
  const bool binary = ext == ".glb";
  if (!loader.WriteGltfSceneToStream(&model, os, /*prettyPrint=*/!binary, binary))
    return error(what + ": writing the animated glTF failed");
  return io::write_file_atomically(path, os.str());
}

Result<WeightFrames> read_gltf_weights(const std::filesystem::path& path) {
  const std::string what = path.string();
  tinygltf::Model model;
  FX_RETURN_IF_ERROR(io::load_gltf_model(path, model));
  for (size_t a = 0; a < model.animations.size(); ++a) {
    const tinygltf::Animation& anim = model.animations[a];
    for (const tinygltf::AnimationChannel& ch : anim.channels) {
      if (ch.target_path != "weights") continue;
      const std::string where = what + ": animation " + std::to_string(a) +
                                (anim.name.empty() ? std::string() : " ('" + anim.name + "')");
      if (ch.target_node < 0 || ch.target_node >= static_cast<int>(model.nodes.size()) ||
          model.nodes[size_t(ch.target_node)].mesh < 0 ||
          model.nodes[size_t(ch.target_node)].mesh >= static_cast<int>(model.meshes.size()))
        return error(where + " drives the weights of a node without a mesh");
      const tinygltf::Mesh& mesh = model.meshes[size_t(model.nodes[size_t(ch.target_node)].mesh)];
      WeightFrames w;
      w.names = io::gltf_target_names(mesh);
      if (w.names.empty())
        return error(where + ": its mesh" + (mesh.name.empty() ? std::string() : " '" + mesh.name + "'") +
                     " names no morph targets (extras.targetNames), so its weights cannot be matched to the "
                     "rig's shapes");
      const size_t targets = w.names.size();
      if (!mesh.primitives.empty() && mesh.primitives[0].targets.size() != targets)
        return error(where + ": its mesh has " + std::to_string(mesh.primitives[0].targets.size()) +
                     " morph targets but " + std::to_string(targets) + " target names");
      if (ch.sampler < 0 || ch.sampler >= static_cast<int>(anim.samplers.size()))
        return error(where + ": a channel without its sampler");
      const tinygltf::AnimationSampler& sampler = anim.samplers[size_t(ch.sampler)];
      std::vector<double> times, values;
      FX_RETURN_IF_ERROR(io::read_gltf_accessor(model, sampler.input, 1, times, where + " (key times)"));
      FX_RETURN_IF_ERROR(io::read_gltf_accessor(model, sampler.output, 1, values, where + " (weights)"));
      w.times.assign(times.begin(), times.end());
      const bool cubic = sampler.interpolation == "CUBICSPLINE";
      const size_t keys = w.times.size(), per_key = (cubic ? 3 : 1) * targets;
      if (keys == 0) return error(where + ": no keys");
      if (values.size() != keys * per_key)
        return error(where + ": " + std::to_string(values.size()) + " weights for " + std::to_string(keys) +
                     " keys of " + std::to_string(targets) + " targets" + (cubic ? " (cubic spline: 3 per target)" : ""));
      for (size_t k = 0; k < keys; ++k)
        if (!std::isfinite(w.times[k]) || (k && w.times[k] <= w.times[k - 1]))
          return error(where + ": key times must be finite and increasing (key " + std::to_string(k) + ")");
      w.weights.resize(Eigen::Index(keys), Eigen::Index(targets));
      const size_t offset = cubic ? targets : 0;  // a cubic key: in-tangents, values, out-tangents
      for (size_t k = 0; k < keys; ++k)
        for (size_t t = 0; t < targets; ++t)
          w.weights(Eigen::Index(k), Eigen::Index(t)) = static_cast<float>(values[k * per_key + offset + t]);
      if (!w.weights.allFinite()) return error(where + ": weights that are not finite");
      return w;
    }
  }
  return error(what + ": no animation of morph weights in it (a channel with target path \"weights\")");
}

}  // namespace facexfer::transfer
