#include "host/transfer/target_shapes.h"

#include <map>

#include "host/transfer/sequence.h"

namespace facexfer::transfer {

Result<Rig> with_target_shapes(const Rig& transferred, const std::vector<std::string>& own_names,
                               const std::vector<MatrixX3f>& own_deltas, TargetShapes* info) {
  if (own_names.size() != own_deltas.size())
    return error("the target's own shapes: " + std::to_string(own_names.size()) + " names for " +
                 std::to_string(own_deltas.size()) + " shapes");
  const Eigen::Index nv = transferred.neutral.num_vertices();
  for (size_t k = 0; k < own_deltas.size(); ++k)
    if (own_deltas[k].rows() != nv)
      return error("the target's own shape '" + own_names[k] + "' has " + std::to_string(own_deltas[k].rows()) +
                   " rows, the transferred rig " + std::to_string(nv) + " vertices");
  // The transferred shape each own name stands for: the same name, else the one shape of the
  // same shape_key (ARKit's eyeBlinkLeft for ICT FaceKit's eyeBlink_L), each taken once.
  std::map<std::string, size_t> by_name;
  std::map<std::string, std::vector<size_t>> by_key;
  for (size_t k = 0; k < transferred.names.size(); ++k) {
    by_name.emplace(transferred.names[k], k);
    by_key[shape_key(transferred.names[k])].push_back(k);
  }
  std::vector<bool> used(transferred.names.size(), false);
  std::vector<int> match(own_names.size(), -1);
  for (size_t k = 0; k < own_names.size(); ++k)
    if (const auto it = by_name.find(own_names[k]); it != by_name.end()) {
      match[k] = static_cast<int>(it->second);
      used[it->second] = true;
    }
  for (size_t k = 0; k < own_names.size(); ++k) {
    if (match[k] >= 0) continue;
    const auto it = by_key.find(shape_key(own_names[k]));
    if (it == by_key.end() || it->second.size() != 1 || used[it->second[0]]) continue;
    match[k] = static_cast<int>(it->second[0]);
    used[it->second[0]] = true;
  }
  TargetShapes made;
  Rig out;
  out.neutral = transferred.neutral;
  out.landmarks = transferred.landmarks;
  for (size_t k = 0; k < own_names.size(); ++k) {
    out.names.push_back(own_names[k]);
    if (match[k] >= 0) {
      const auto t = static_cast<size_t>(match[k]);
      out.deltas.push_back(transferred.deltas[t]);
      made.replaced.push_back(own_names[k] == transferred.names[t] ? own_names[k]
                                                                   : own_names[k] + " (by " + transferred.names[t] + ")");
      made.from_transfer.push_back(match[k]);
    } else {
      out.deltas.push_back(own_deltas[k]);
      made.from_transfer.push_back(-1);
    }
  }
  made.kept = own_names.size();
  for (size_t k = 0; k < transferred.names.size(); ++k) {
    if (used[k]) continue;
    out.names.push_back(transferred.names[k]);
    out.deltas.push_back(transferred.deltas[k]);
    made.from_transfer.push_back(static_cast<int>(k));
  }
  if (info) *info = std::move(made);
  return out;
}

}  // namespace facexfer::transfer
