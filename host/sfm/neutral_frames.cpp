#include "host/sfm/neutral_frames.h"

#include <algorithm>
#include <limits>

namespace facexfer::sfm {

NeutralSelection select_neutral_frames(const std::vector<LandmarkFit>& fits, double threshold) {
  NeutralSelection s;
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < static_cast<int>(fits.size()); ++i) {
    const double r = fits[static_cast<size_t>(i)].residual;
    if (r < best) best = r, s.reference = i;
    (r <= threshold ? s.kept : s.overreacted).push_back(i);
  }
  return s;
}

std::vector<int> select_pose_diverse_frames(const std::vector<LandmarkFit>& fits, const std::vector<int>& kept,
                                            int reference, int count) {
  std::vector<int> chosen;
  if (reference < 0 || count <= 0) return chosen;
  chosen.push_back(reference);
  std::vector<double> dist(kept.size());
  for (size_t k = 0; k < kept.size(); ++k)
    dist[k] = kept[k] == reference ? -1.0
                                   : rotation_angle_deg(fits[static_cast<size_t>(kept[k])].rotation,
                                                        fits[static_cast<size_t>(reference)].rotation);
  while (static_cast<int>(chosen.size()) < count) {
    size_t best = kept.size();
    for (size_t k = 0; k < kept.size(); ++k)
      if (dist[k] >= 0 && (best == kept.size() || dist[k] > dist[best])) best = k;
    if (best == kept.size()) break;
    const int pick = kept[best];
    chosen.push_back(pick);
    dist[best] = -1.0;
    for (size_t k = 0; k < kept.size(); ++k)
      if (dist[k] >= 0)
        dist[k] = std::min(dist[k], rotation_angle_deg(fits[static_cast<size_t>(kept[k])].rotation,
                                                       fits[static_cast<size_t>(pick)].rotation));
  }
  std::sort(chosen.begin() + 1, chosen.end());
  return chosen;
}

}  // namespace facexfer::sfm
