#include "host/transfer/arkit.h"

#include <algorithm>

#include "host/transfer/sequence.h"

namespace facexfer::transfer {

const std::vector<std::string> kArkitShapeNames = {
    "eyeBlinkLeft",      "eyeLookDownLeft",    "eyeLookInLeft",       "eyeLookOutLeft",   "eyeLookUpLeft",
    "eyeSquintLeft",     "eyeWideLeft",        "eyeBlinkRight",       "eyeLookDownRight", "eyeLookInRight",
    "eyeLookOutRight",   "eyeLookUpRight",     "eyeSquintRight",      "eyeWideRight",     "jawForward",
    "jawRight",          "jawLeft",            "jawOpen",             "mouthClose",       "mouthFunnel",
    "mouthPucker",       "mouthRight",         "mouthLeft",           "mouthSmileLeft",   "mouthSmileRight",
    "mouthFrownLeft",    "mouthFrownRight",    "mouthDimpleLeft",     "mouthDimpleRight", "mouthStretchLeft",
    "mouthStretchRight", "mouthRollLower",     "mouthRollUpper",      "mouthShrugLower",  "mouthShrugUpper",
    "mouthPressLeft",    "mouthPressRight",    "mouthLowerDownLeft",  "mouthLowerDownRight", "mouthUpperUpLeft",
    "mouthUpperUpRight", "browDownLeft",       "browDownRight",       "browInnerUp",      "browOuterUpLeft",
    "browOuterUpRight",  "cheekPuff",          "cheekSquintLeft",     "cheekSquintRight", "noseSneerLeft",
    "noseSneerRight",    "tongueOut"};

ArkitNames arkit_names(const std::vector<std::string>& shape_names) {
  ArkitNames plan;
  plan.names = shape_names;
  std::vector<bool> taken(kArkitShapeNames.size(), false);
  for (size_t s = 0; s < shape_names.size(); ++s) {
    const std::string key = shape_key(shape_names[s]);
    const auto it = std::find_if(kArkitShapeNames.begin(), kArkitShapeNames.end(),
                                 [&](const std::string& a) { return shape_key(a) == key; });
    const size_t a = size_t(it - kArkitShapeNames.begin());
    if (it == kArkitShapeNames.end() || taken[a]) {
      plan.unmatched.push_back(shape_names[s]);
      continue;
    }
    taken[a] = true;
    plan.renamed += plan.names[s] != *it;
    plan.names[s] = *it;
  }
  auto find = [&](const std::string& key) {
    for (size_t s = 0; s < shape_names.size(); ++s)
      if (shape_key(shape_names[s]) == key) return s;
    return shape_names.size();
  };
  for (size_t a = 0; a < kArkitShapeNames.size(); ++a) {
    if (taken[a]) continue;
    const std::string key = shape_key(kArkitShapeNames[a]);
    const size_t l = find(key + "l"), r = find(key + "r");
    // Only a name with no side of its own has halves (browInnerUp; not jawLeft as "jawl" + "l").
    const std::string& n = kArkitShapeNames[a];
    const bool sided = n.size() > 4 && (n.compare(n.size() - 4, 4, "Left") == 0 ||
                                        (n.size() > 5 && n.compare(n.size() - 5, 5, "Right") == 0));
    if (l < shape_names.size() && r < shape_names.size() && !sided)
      plan.sums.push_back({kArkitShapeNames[a], {l, r}});
    else
      plan.missing.push_back(kArkitShapeNames[a]);
  }
  // The halves of a sum are accounted for: they are not "unmatched".
  for (const auto& [name, lr] : plan.sums)
    for (size_t h : lr)
      plan.unmatched.erase(std::remove(plan.unmatched.begin(), plan.unmatched.end(), shape_names[h]), plan.unmatched.end());
  return plan;
}

void apply_arkit_names(const ArkitNames& plan, Rig& rig) {
  rig.names = plan.names;
  for (const auto& [name, lr] : plan.sums) {
    rig.names.push_back(name);
    rig.deltas.push_back(rig.deltas[lr[0]] + rig.deltas[lr[1]]);
  }
}

std::string describe(const ArkitNames& plan) {
  const size_t present = kArkitShapeNames.size() - plan.missing.size();
  std::string s = std::to_string(present) + " of ARKit's " + std::to_string(kArkitShapeNames.size()) + " shapes";
  if (!plan.sums.empty()) {
    std::vector<std::string> sums;
    for (const auto& [name, lr] : plan.sums) sums.push_back(name + " = " + plan.names[lr[0]] + " + " + plan.names[lr[1]]);
    s += "; added as the sum of their halves: " + join_names(sums);
  }
  if (!plan.missing.empty()) s += "; missing: " + join_names(plan.missing);
  if (!plan.unmatched.empty()) s += "; kept under their own names: " + join_names(plan.unmatched);
  return s;
}

}  // namespace facexfer::transfer
