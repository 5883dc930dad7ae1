#include "host/transfer/target_shapes.h"

#include <map>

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
  std::map<std::string, size_t> transferred_index;
  for (size_t k = 0; k < transferred.names.size(); ++k) transferred_index.emplace(transferred.names[k], k);
  TargetShapes made;
  Rig out;
  out.neutral = transferred.neutral;
  out.landmarks = transferred.landmarks;
  std::vector<bool> used(transferred.names.size(), false);
  for (size_t k = 0; k < own_names.size(); ++k) {
    out.names.push_back(own_names[k]);
    if (const auto it = transferred_index.find(own_names[k]); it != transferred_index.end()) {
      out.deltas.push_back(transferred.deltas[it->second]);
      used[it->second] = true;
      made.replaced.push_back(own_names[k]);
      made.from_transfer.push_back(static_cast<int>(it->second));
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
