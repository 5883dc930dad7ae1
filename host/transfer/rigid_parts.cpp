#include "host/transfer/rigid_parts.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <limits>
#include <string>

#include "host/mapping/build_mapping.h"

namespace facexfer::transfer {

namespace {

// The rigid motion (R, t) that best carries the rows `idx` of X onto those of X + D (Kabsch, no
// scaling). `ok` false where they span no plane.
struct Motion {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  bool ok = false;
};

Motion fit_motion(const MatrixX3f& X, const MatrixX3f& D, const std::vector<int32_t>& idx) {
  Motion m;
  if (idx.size() < 3) return m;
  Eigen::Matrix3Xd a(3, Eigen::Index(idx.size())), b(3, Eigen::Index(idx.size()));
  for (size_t i = 0; i < idx.size(); ++i) {
    a.col(Eigen::Index(i)) = X.row(idx[i]).transpose().cast<double>();
    b.col(Eigen::Index(i)) = (X.row(idx[i]) + D.row(idx[i])).transpose().cast<double>();
  }
  // Spanning a plane: the centred points' second singular value is not negligible.
  const Eigen::Matrix3Xd c = a.colwise() - a.rowwise().mean();
  const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::Matrix3d>(c * c.transpose()).singularValues();
  if (!(sv(1) > 1e-12 * sv(0)) || !(sv(0) > 0)) return m;
  const Eigen::Matrix4d u = Eigen::umeyama(a, b, false);
  m.R = u.topLeftCorner<3, 3>();
  m.t = u.topRightCorner<3, 1>();
  m.ok = true;
  return m;
}

// The largest distance, over the n vertices idx[0..n), between where `m` puts a vertex and where
// X + D has it.
double misfit(const Motion& m, const MatrixX3f& X, const MatrixX3f& D, const int32_t* idx, size_t n) {
  double worst = 0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d x = X.row(idx[i]).transpose().cast<double>();
    const Eigen::Vector3d y = (X.row(idx[i]) + D.row(idx[i])).transpose().cast<double>();
    worst = std::max(worst, (m.R * x + m.t - y).norm());
  }
  return worst;
}

}  // namespace

Result<RigidParts> find_rigid_parts(const Mesh& source, const Landmarks& source_landmarks,
                                    const std::vector<MatrixX3f>& source_deltas, const Mesh& target,
                                    const Landmarks& target_landmarks, const Mapping& mapping,
                                    const RigidPartsOptions& options) {
  for (size_t k = 0; k < source_deltas.size(); ++k)
    if (source_deltas[k].rows() != source.num_vertices())
      return error("rigid parts: source shape " + std::to_string(k) + " has " +
                   std::to_string(source_deltas[k].rows()) + " rows, the source " +
                   std::to_string(source.num_vertices()) + " vertices");
  if (static_cast<int64_t>(mapping.source_triangle.size()) != target.num_vertices())
    return error("rigid parts: the mapping is not the target's");
  RigidParts out;
  int32_t num_source_parts = 0, num_target_parts = 0;
  const std::vector<int32_t> sp = mapping::landmark_free_parts(source, source_landmarks, &num_source_parts);
  const std::vector<int32_t> tp = mapping::landmark_free_parts(target, target_landmarks, &num_target_parts);
  if (num_source_parts == 0 || num_target_parts == 0) return out;
  std::vector<std::vector<int32_t>> source_part(static_cast<size_t>(num_source_parts));
  for (int32_t v = 0; v < source.num_vertices(); ++v)
    if (sp[size_t(v)] >= 0) source_part[size_t(sp[size_t(v)])].push_back(v);

  // Source groups: rigid parts that move as one in every shape. A part joins the first group
  // whose first part's motion, in every shape, carries it too within the tolerance.
  // A shape that moves nothing still allows rounding: a millionth of the source's size.
  const Bounds b = bounds(source.V);
  const double floor = 1e-6 * double((b.max - b.min).norm());
  std::vector<double> tol(source_deltas.size());
  for (size_t k = 0; k < source_deltas.size(); ++k)
    tol[k] = std::max(floor, options.tolerance * (source_deltas[k].rows()
                                                      ? double(source_deltas[k].rowwise().norm().maxCoeff())
                                                      : 0.0));
  std::vector<int32_t> group(static_cast<size_t>(num_source_parts), -1);
  std::vector<std::vector<Motion>> group_motion;  // per group, per shape: its first part's motion
  // Whether group g's motion carries the n vertices idx[0..n) too, in every shape.
  auto moves_with = [&](size_t g, const int32_t* idx, size_t n) {
    for (size_t k = 0; k < source_deltas.size(); ++k)
      if (misfit(group_motion[g][k], source.V, source_deltas[k], idx, n) > tol[k]) return false;
    return true;
  };
  for (int32_t p = 0; p < num_source_parts; ++p) {
    const std::vector<int32_t>& idx = source_part[size_t(p)];
    std::vector<Motion> motion(source_deltas.size());
    bool rigid = true;
    for (size_t k = 0; k < source_deltas.size() && rigid; ++k) {
      motion[k] = fit_motion(source.V, source_deltas[k], idx);
      rigid = motion[k].ok && misfit(motion[k], source.V, source_deltas[k], idx.data(), idx.size()) <= tol[k];
    }
    if (!rigid) continue;
    for (size_t g = 0; g < group_motion.size() && group[size_t(p)] < 0; ++g)
      if (moves_with(g, idx.data(), idx.size())) group[size_t(p)] = static_cast<int32_t>(g);
    if (group[size_t(p)] < 0) {
      group[size_t(p)] = static_cast<int32_t>(group_motion.size());
      group_motion.push_back(std::move(motion));
    }
  }
  if (group_motion.empty()) return out;
  // Per source vertex, its group: that of its rigid part (`part_group`), and also, on a soft
  // part, the first group whose motion carries the vertex too in every shape (`vertex_group`).
  // ICT FaceKit's gums and mouth bag are one part that stretches as the jaw opens, but its upper
  // gums stand still with the upper teeth and its lower gums turn with the jaw.
  std::vector<int32_t> part_group(static_cast<size_t>(source.num_vertices()), -1);
  std::vector<int32_t> vertex_group = part_group;
  for (int32_t p = 0; p < num_source_parts; ++p)
    for (int32_t v : source_part[size_t(p)]) {
      if (group[size_t(p)] >= 0) {
        part_group[size_t(v)] = vertex_group[size_t(v)] = group[size_t(p)];
        continue;
      }
      for (size_t g = 0; g < group_motion.size() && vertex_group[size_t(v)] < 0; ++g)
        if (moves_with(g, &v, 1)) vertex_group[size_t(v)] = static_cast<int32_t>(g);
    }

  // Each target part: the group most of its vertices land on (their foot's heaviest corner),
  // counting first only the rigid source parts, and where that gives no verdict the soft parts'
  // vertices too, which must then be nearly all on one group (options.soft_majority). The first
  // count decides the Jeeliz boy's teeth rows, the second then its tongue and mouth floor.
  std::vector<std::vector<int32_t>> target_part(static_cast<size_t>(num_target_parts));
  for (int32_t v = 0; v < target.num_vertices(); ++v)
    if (tp[size_t(v)] >= 0) target_part[size_t(tp[size_t(v)])].push_back(v);
  auto group_of = [&](int32_t v, const std::vector<int32_t>& of) {
    const int32_t t = mapping.source_triangle[size_t(v)];
    if (t < 0 || t >= source.num_faces()) return -1;
    int k = 0;
    for (int j = 1; j < 3; ++j)
      if (mapping.bary(v, j) > mapping.bary(v, k)) k = j;
    return of[size_t(source.F(t, k))];
  };
  // The votes of a part's vertices under `of`: the two groups with the most.
  struct Count {
    int32_t best = -1, second = -1;
    int64_t best_votes = 0, second_votes = 0;
  };
  auto count = [&](const std::vector<int32_t>& verts, const std::vector<int32_t>& of) {
    std::vector<int64_t> votes(group_motion.size(), 0);
    for (int32_t v : verts)
      if (const int32_t g = group_of(v, of); g >= 0) ++votes[size_t(g)];
    Count c;
    for (size_t g = 0; g < votes.size(); ++g) {
      if (votes[g] > c.best_votes) {
        c.second = c.best;
        c.second_votes = c.best_votes;
        c.best = static_cast<int32_t>(g);
        c.best_votes = votes[g];
      } else if (votes[g] > c.second_votes) {
        c.second = static_cast<int32_t>(g);
        c.second_votes = votes[g];
      }
    }
    return c;
  };
  // The count's group (at least `share` of the n vertices on it, and `margin` times as many as on
  // any other group), or -1 for no verdict.
  auto verdict = [&](const Count& c, size_t n, double share) {
    if (c.best < 0 || double(c.best_votes) < share * double(n)) return -1;
    return double(c.best_votes) >= options.margin * double(c.second_votes) ? c.best : -1;
  };
  // A near tie between two groups that together hold nearly all of the part (soft_majority): the
  // face around the part decides. Its nearest face vertices (to up to 256 of the part's) land on
  // the source skin; the group whose rigid motion better matches the skin's own motion there, over
  // all shapes, wins. The Jeeliz fox's lower teeth (190 / 176 on the still and the turning teeth) sit by skin
  // that moves with the jaw (mean misfit over four jaw shapes 1.14 against 1.94 for standing
  // still): they turn with the jaw, as its artist's morph6 turns them; its upper teeth, 0.28
  // against 1.33.
  std::vector<int32_t> face;
  for (int32_t v = 0; v < target.num_vertices(); ++v)
    if (tp[size_t(v)] < 0 && mapping.source_triangle[size_t(v)] >= 0 &&
        mapping.source_triangle[size_t(v)] < source.num_faces())
      face.push_back(v);
  auto by_the_face = [&](const std::vector<int32_t>& verts, const Count& c) {
    if (face.empty() || c.second < 0 ||
        double(c.best_votes + c.second_votes) < options.soft_majority * double(verts.size()))
      return -1;
    std::vector<int32_t> skin;
    const size_t stride = std::max<size_t>(1, verts.size() / 256);
    for (size_t i = 0; i < verts.size(); i += stride) {
      const Eigen::Vector3f x = target.V.row(verts[i]).transpose();
      int32_t nearest = face[0];
      float best = std::numeric_limits<float>::infinity();
      for (int32_t f : face)
        if (const float d = (target.V.row(f).transpose() - x).squaredNorm(); d < best) {
          best = d;
          nearest = f;
        }
      skin.push_back(nearest);
    }
    std::sort(skin.begin(), skin.end());
    skin.erase(std::unique(skin.begin(), skin.end()), skin.end());
    double misfit_of[2] = {0, 0};
    for (int32_t f : skin) {
      SurfacePoint foot;
      foot.triangle = mapping.source_triangle[size_t(f)];
      foot.bary = mapping.bary.row(f).transpose();
      const Eigen::Vector3d p = value_at(source.V, source.F, foot).cast<double>();
      for (size_t k = 0; k < source_deltas.size(); ++k) {
        const Eigen::Vector3d d = value_at(source_deltas[k], source.F, foot).cast<double>();
        for (int w = 0; w < 2; ++w) {
          const Motion& m = group_motion[size_t(w == 0 ? c.best : c.second)][k];
          misfit_of[w] += (m.R * p + m.t - p - d).norm();
        }
      }
    }
    return misfit_of[1] < misfit_of[0] ? c.second : c.best;
  };
  for (std::vector<int32_t>& verts : target_part) {
    const std::vector<int32_t>* of = &part_group;
    const Count first = count(verts, *of);
    int32_t g = verdict(first, verts.size(), options.majority);
    if (g < 0) g = by_the_face(verts, first);
    if (g < 0) g = verdict(count(verts, *(of = &vertex_group)), verts.size(), options.soft_majority);
    if (g < 0) continue;
    RigidParts::Part part;
    for (int32_t v : verts)
      if (group_of(v, *of) == g) part.anchors.push_back(v);
    // Every vertex on the group: the part moves with it already, vertex by vertex, and keeps the
    // source's own motion (ICT FaceKit's lower teeth are rigid within 0.13 mm in jawOpen, not
    // exactly: onto itself the rig comes back as it is).
    if (part.anchors.size() == verts.size()) continue;
    part.vertices = std::move(verts);
    out.parts.push_back(std::move(part));
  }
  return out;
}

void apply_rigid_parts(const RigidParts& parts, const MatrixX3f& target_neutral, std::vector<MatrixX3f>& fields) {
  for (MatrixX3f& D : fields)
    for (const RigidParts::Part& part : parts.parts) {
      // Anchors that do not move: the part stays exactly still (a fit would leave rounding).
      const bool still = std::all_of(part.anchors.begin(), part.anchors.end(),
                                     [&](int32_t v) { return D.row(v).isZero(0); });
      if (still && !part.anchors.empty()) {
        for (int32_t v : part.vertices) D.row(v).setZero();
        continue;
      }
      const Motion m = fit_motion(target_neutral, D, part.anchors);
      if (!m.ok) continue;
      for (int32_t v : part.vertices) {
        const Eigen::Vector3d x = target_neutral.row(v).transpose().cast<double>();
        D.row(v) = (m.R * x + m.t - x).cast<float>().transpose();
      }
    }
}

}  // namespace facexfer::transfer
