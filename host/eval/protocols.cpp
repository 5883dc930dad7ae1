#include "host/eval/protocols.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

#include "host/core/file_util.h"
#include "host/io/landmarks_json.h"
#include "host/io/obj.h"
#include "host/io/rig.h"
#include "host/mapping/build_mapping.h"
#include "host/mapping/canonical.h"
#include "host/mapping/remesh.h"
#include "host/transfer/quality.h"

namespace facexfer::eval {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

void say(const EvalOptions& o, const std::string& line) {
  if (o.log) o.log(line);
}

std::string device_name(const vk::Device* device) { return device ? device->info().name : "CPU reference"; }

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// The rows [0, end) of a field.
MatrixX3f head(const MatrixX3f& m, Eigen::Index end) { return m.topRows(std::min<Eigen::Index>(end, m.rows())); }

// Distance between the outer eye corners (iBUG 36, 45): the face size used to bring a mesh of
// unknown units to mm through ICT FaceKit's (cm).
double eye_span(const Mesh& mesh, const Landmarks& lm) {
  return (landmark_position(mesh, lm.points[36]) - landmark_position(mesh, lm.points[45])).norm();
}

// The shared meshes that can be targets (folder, mesh file), each with its landmark sidecar. The
// fox's 68 points were placed by hand (dlib finds no face on it; tests/data/landmarks/README.md).
struct SharedMesh {
  const char* folder;
  const char* file;
};
constexpr SharedMesh kSharedMeshes[] = {{"jeeliz-boy", "jeeliz-boy"},  // a folder rig: base.obj + its 11 morphs
                                        {"mediapipe", "mediapipe/canonical_face_model.obj"},
                                        {"lee-perry-smith", "lee-perry-smith/LeePerrySmith.obj"},
                                        {"jeeliz-fox", "jeeliz-fox"}};  // likewise (its morphs: the openings' reference)

Result<mapping::Remeshed> remesh_to(const Mesh& mesh, const std::vector<char>& keep, int vertices, uint32_t seed) {
  // A probe grid measures which fraction of the rays hits the kept part, then the grid is sized
  // so that about `vertices` rays hit (azimuth twice as fine as elevation: the sphere's aspect).
  mapping::RemeshOptions probe;
  probe.azimuth_steps = 80;
  probe.elevation_steps = 40;
  probe.seed = seed;
  FX_ASSIGN_OR_RETURN(mapping::Remeshed p, mapping::remesh_by_rays(mesh, keep, probe));
  const double fraction = double(p.mesh.num_vertices()) / (80.0 * 40.0);
  const double rays = vertices / std::max(fraction, 1e-3);
  mapping::RemeshOptions o;
  o.elevation_steps = std::max(4, int(std::lround(std::sqrt(rays / 2))));
  o.azimuth_steps = 2 * o.elevation_steps;
  o.seed = seed;
  return mapping::remesh_by_rays(mesh, keep, o);
}

}  // namespace

MatrixX3f sample_field(const Mesh& mesh, const MatrixX3f& field, const std::vector<int32_t>& triangle,
                       const MatrixX3f& bary) {
  MatrixX3f out(static_cast<Eigen::Index>(triangle.size()), 3);
  for (Eigen::Index i = 0; i < out.rows(); ++i) {
    const int32_t t = triangle[static_cast<size_t>(i)];
    out.row(i) = bary(i, 0) * field.row(mesh.F(t, 0)) + bary(i, 1) * field.row(mesh.F(t, 1)) +
                 bary(i, 2) * field.row(mesh.F(t, 2));
  }
  return out;
}

Result<std::vector<MatrixX3f>> nearest_vertex_copy(const Mesh& source, const Landmarks& source_landmarks,
                                                   const Mesh& target, const Landmarks& target_landmarks,
                                                   const std::vector<MatrixX3f>& fields) {
  FX_ASSIGN_OR_RETURN(mapping::Similarity fs_, mapping::canonical_frame(landmark_positions(source, source_landmarks)));
  FX_ASSIGN_OR_RETURN(mapping::Similarity ft, mapping::canonical_frame(landmark_positions(target, target_landmarks)));
  const MatrixX3f cs = fs_.apply(source.V), ct = ft.apply(target.V);
  // A uniform grid over the source's canonical points; each query searches growing shells of
  // cells until the best distance is inside the searched box (exact nearest neighbour).
  const Bounds b = bounds(cs);
  const Eigen::Vector3f ext = (b.max - b.min).cwiseMax(1e-6f);
  const double cells_wanted = std::max<double>(1, double(cs.rows()) / 4);
  const float cell = float(std::cbrt(double(ext.x()) * ext.y() * ext.z() / cells_wanted));
  const Eigen::Vector3i n = ((ext / cell).array().floor().cast<int>() + 1).matrix();
  std::vector<std::vector<int32_t>> grid(size_t(n.x()) * n.y() * n.z());
  auto cell_of = [&](const Eigen::Vector3f& p) {
    Eigen::Vector3i c = ((p - b.min) / cell).array().floor().cast<int>().matrix();
    return c.cwiseMax(0).cwiseMin(n - Eigen::Vector3i::Ones()).eval();
  };
  for (Eigen::Index v = 0; v < cs.rows(); ++v) {
    const Eigen::Vector3i c = cell_of(cs.row(v).transpose());
    grid[(size_t(c.z()) * n.y() + c.y()) * n.x() + c.x()].push_back(static_cast<int32_t>(v));
  }
  std::vector<int32_t> nearest(static_cast<size_t>(ct.rows()));
  for (Eigen::Index q = 0; q < ct.rows(); ++q) {
    const Eigen::Vector3f p = ct.row(q).transpose();
    const Eigen::Vector3i c = cell_of(p);
    float best = std::numeric_limits<float>::infinity();
    int32_t arg = 0;
    for (int r = 0;; ++r) {
      for (int z = c.z() - r; z <= c.z() + r; ++z)
        for (int y = c.y() - r; y <= c.y() + r; ++y)
          for (int x = c.x() - r; x <= c.x() + r; ++x) {
            if (std::max({std::abs(x - c.x()), std::abs(y - c.y()), std::abs(z - c.z())}) != r) continue;
            if (x < 0 || y < 0 || z < 0 || x >= n.x() || y >= n.y() || z >= n.z()) continue;
            for (int32_t v : grid[(size_t(z) * n.y() + y) * n.x() + x]) {
              const float d = (cs.row(v).transpose() - p).squaredNorm();
              if (d < best || (d == best && v < arg)) best = d, arg = v;
            }
          }
      // Everything within r cells of the query's cell is searched: done once the best distance
      // is below the distance to the searched box's boundary (or the grid is exhausted).
      const Eigen::Vector3f lo = b.min + (c.cast<float>().array() - float(r)).matrix() * cell;
      const Eigen::Vector3f hi = b.min + (c.cast<float>().array() + float(r + 1)).matrix() * cell;
      const float margin = std::min((p - lo).minCoeff(), (hi - p).minCoeff());
      if ((std::isfinite(best) && margin > 0 && best <= margin * margin) || r > n.maxCoeff()) break;
    }
    nearest[static_cast<size_t>(q)] = arg;
  }
  // Source displacement -> canonical frame (rotation only) -> target frame.
  const Eigen::Matrix3f R = (ft.rotation.transpose() * fs_.rotation).cast<float>();
  std::vector<MatrixX3f> out;
  for (const MatrixX3f& f : fields) {
    MatrixX3f d(ct.rows(), 3);
    for (Eigen::Index q = 0; q < ct.rows(); ++q) d.row(q) = (R * f.row(nearest[size_t(q)]).transpose()).transpose();
    out.push_back(std::move(d));
  }
  return out;
}

// ---------------------------------------------------------------- inputs

Result<const Rig*> EvalInputs::source() {
  if (!source_) {
    say(options_, "[evaluate] loading the source rig " + options_.ict_folder.string());
    FX_ASSIGN_OR_RETURN(Rig r, io::load_rig(options_.ict_folder));
    if (r.landmarks.empty()) return error("the source rig " + options_.ict_folder.string() + " has no landmarks");
    if (r.neutral.num_vertices() < kIctSkinEnd)
      return error("the source " + options_.ict_folder.string() + " is not an ICT FaceKit head (" +
                   std::to_string(r.neutral.num_vertices()) + " vertices; the protocols use its part ranges)");
    source_ = std::move(r);
  }
  return &*source_;
}

Result<const std::vector<EvalTarget>*> EvalInputs::shared_targets() {
  if (shared_) return &*shared_;
  FX_ASSIGN_OR_RETURN(const Rig* src, source());
  std::vector<EvalTarget> out;
  EvalTarget self;
  self.name = "ict-facekit";
  self.rig.neutral = src->neutral;
  self.rig.landmarks = src->landmarks;
  out.push_back(std::move(self));
  // Quick mode loads only the meshes --targets names (a quick run asks for one target).
  const std::vector<std::string>& named = options_.targets;
  const double ict_span = eye_span(src->neutral, src->landmarks);
  for (const SharedMesh& m : kSharedMeshes) {
    if (options_.quick && std::find(named.begin(), named.end(), m.folder) == named.end()) continue;
    const fs::path sidecar = options_.landmarks_dir / (std::string(m.folder) + ".landmarks.json");
    if (!fs::exists(sidecar)) {
      say(options_, std::string("[evaluate] ") + m.folder + ": no landmarks (" + sidecar.string() + "), left out");
      continue;
    }
    io::LoadRigOptions lo;
    lo.landmarks = sidecar;
    FX_ASSIGN_OR_RETURN(Rig r, io::load_rig(options_.data_dir / m.file, lo));
    EvalTarget t;
    t.name = m.folder;
    t.rig = std::move(r);
    // Unknown units: brought to mm through the face size of ICT FaceKit (cm).
    t.scale_to_mm = 10 * ict_span / eye_span(t.rig.neutral, t.rig.landmarks);
    out.push_back(std::move(t));
  }
  shared_ = std::move(out);
  return &*shared_;
}

Result<const Rig*> EvalInputs::person() {
  if (person_) return &*person_;
  FX_ASSIGN_OR_RETURN(const Rig* src, source());
  FX_ASSIGN_OR_RETURN(Rig p, mapping::make_ict_person(options_.ict_folder, options_.person_weights));
  double all = 0, face = 0;
  for (Eigen::Index v = 0; v < p.neutral.num_vertices(); ++v) {
    const double d = (p.neutral.V.row(v) - src->neutral.V.row(v)).norm();
    all += d;
    if (v < kIctFaceEnd) face += d;
  }
  offset_all_mm_ = 10 * all / double(p.neutral.num_vertices());
  offset_face_mm_ = 10 * face / kIctFaceEnd;
  say(options_, "[evaluate] far person: mean offset from the generic head " + fmt("%.2f", offset_all_mm_) +
                    " mm (all vertices), " + fmt("%.2f", offset_face_mm_) + " mm (face)");
  person_ = std::move(p);
  return &*person_;
}

Result<EvalTarget> remeshed_person(const Rig& person, int vertices, bool uniform, uint32_t seed) {
  const Mesh& m = person.neutral;
  if (m.num_vertices() < kIctSkinEnd) return error("remeshed_person: not an ICT FaceKit head");
  std::vector<char> keep(size_t(m.num_faces()));
  for (Eigen::Index t = 0; t < m.num_faces(); ++t)
    keep[size_t(t)] = m.F.row(t).maxCoeff() < (uniform ? kIctSkinEnd : kIctFaceEnd);
  FX_ASSIGN_OR_RETURN(mapping::Remeshed re, remesh_to(m, keep, vertices, seed));
  EvalTarget t;
  t.name = "person-" + std::to_string((vertices + 500) / 1000) + "k-" + (uniform ? "uniform" : "face");
  t.sampling = uniform ? "uniform (face, scalp and neck)" : "face-only (openings skipped)";
  t.rig.landmarks = mapping::landmarks_at(re.mesh, landmark_positions(m, person.landmarks));
  t.rig.neutral = std::move(re.mesh);
  t.has_truth = true;
  t.true_triangle = std::move(re.true_triangle);
  t.true_bary = std::move(re.true_bary);
  return t;
}

Result<const std::vector<EvalTarget>*> EvalInputs::persons() {
  if (persons_) return &*persons_;
  FX_ASSIGN_OR_RETURN(const Rig* p, person());
  std::vector<EvalTarget> out;
  std::vector<int> sizes = options_.remesh_sizes;
  if (options_.quick) sizes.resize(std::min<size_t>(sizes.size(), 1));
  for (int n : sizes) {
    for (int uniform = 0; uniform < (options_.quick ? 1 : 2); ++uniform) {
      const auto t0 = Clock::now();
      FX_ASSIGN_OR_RETURN(EvalTarget t, remeshed_person(*p, n, uniform != 0, 7u + uint32_t(n)));
      say(options_, "[evaluate] remeshed " + t.name + ": " + std::to_string(t.rig.neutral.num_vertices()) +
                        " vertices, " + std::to_string(t.rig.neutral.num_faces()) + " triangles (" +
                        fmt("%.1f", seconds_since(t0)) + " s)");
      out.push_back(std::move(t));
    }
  }
  persons_ = std::move(out);
  return &*persons_;
}

Result<const Mapping*> EvalInputs::forward_mapping(const EvalTarget& target, double* seconds) {
  for (const CachedMapping& c : mappings_)
    if (c.name == target.name) {
      if (seconds) *seconds = c.seconds;
      return &c.mapping;
    }
  FX_ASSIGN_OR_RETURN(const Rig* src, source());
  const auto t0 = Clock::now();
  mapping::MappingReport report;
  FX_ASSIGN_OR_RETURN(Mapping m, mapping::build_mapping(src->neutral, src->landmarks, target.rig.neutral,
                                                        target.rig.landmarks, options_.transfer.mapping,
                                                        options_.device, &report));
  mappings_.push_back({target.name, std::move(m), seconds_since(t0)});
  if (seconds) *seconds = mappings_.back().seconds;
  return &mappings_.back().mapping;
}

Result<const Mapping*> EvalInputs::backward_mapping(const EvalTarget& target) {
  const std::string key = target.name + " -> source";
  for (const CachedMapping& c : mappings_)
    if (c.name == key) return &c.mapping;
  FX_ASSIGN_OR_RETURN(const Rig* src, source());
  const auto t0 = Clock::now();
  mapping::MappingReport report;
  FX_ASSIGN_OR_RETURN(Mapping m, mapping::build_mapping(target.rig.neutral, target.rig.landmarks, src->neutral,
                                                        src->landmarks, options_.transfer.mapping, options_.device,
                                                        &report));
  mappings_.push_back({key, std::move(m), seconds_since(t0)});
  return &mappings_.back().mapping;
}

// ---------------------------------------------------------------- double transfer

namespace {
transfer::TransferOptions transfer_options(const EvalOptions& o) {
  transfer::TransferOptions t = o.transfer;
  t.shapes.clear();
  t.quality = false;
  t.keep_unsmoothed = false;
  return t;
}

// The transfer options with the lid fit of ICT FaceKit onto a target (as transfer_rig makes it:
// the source's most closed lids over all its shapes), when lids are fitted, its rigid parts and
// both faces' eyes.
Result<transfer::TransferOptions> forward_options(const EvalOptions& o, const Rig& src, const Mesh& target,
                                                  const Landmarks& target_lm, const Mapping& m) {
  transfer::TransferOptions t = transfer_options(o);
  if (t.fit_lids) {
    FX_ASSIGN_OR_RETURN(t.lid_fit, transfer::fit_lids(src.neutral, src.landmarks, src.deltas, target, target_lm, m));
  }
  if (t.rigid_parts) {
    FX_ASSIGN_OR_RETURN(t.rigid, transfer::find_rigid_parts(src.neutral, src.landmarks, src.deltas, target, target_lm, m));
  }
  if (t.lids_in_front)
    transfer::find_eye_parts_of_both(src.neutral, src.landmarks, target, target_lm, &t.source_eyes, &t.target_eyes);
  return t;
}

// Fields of the source carried onto `target` through `forward` (ICT FaceKit -> target), with the
// lid fit of the protocols (forward_options).
Result<std::vector<MatrixX3f>> carry_there(const EvalOptions& o, const Rig& src, const EvalTarget& target,
                                           const std::vector<MatrixX3f>& fields, const Mapping& forward) {
  FX_ASSIGN_OR_RETURN(transfer::TransferOptions topt,
                      forward_options(o, src, target.rig.neutral, target.rig.landmarks, forward));
  FX_ASSIGN_OR_RETURN(transfer::FieldsResult r, transfer::transfer_fields(src.neutral, src.landmarks,
                                                                          target.rig.neutral, forward, fields, topt,
                                                                          o.device));
  return std::move(r.fields);
}

// Fields of the source carried onto `target` through the shared forward mapping.
Result<std::vector<MatrixX3f>> carry_forward(EvalInputs& in, const EvalTarget& target,
                                             const std::vector<MatrixX3f>& fields) {
  FX_ASSIGN_OR_RETURN(const Rig* src, in.source());
  FX_ASSIGN_OR_RETURN(const Mapping* m, in.forward_mapping(target));
  return carry_there(in.options(), *src, target, fields, *m);
}

// The way back of a double transfer: `there` (carry_there of the paper's expressions, then, when
// lids are fitted, the two blinks: on the way back they are the target's closing shapes, from
// which the lid fit back onto ICT FaceKit is made) through `backward` (target -> ICT FaceKit):
// the first `expressions` fields back on ICT FaceKit.
Result<std::vector<MatrixX3f>> carry_back(const EvalOptions& o, const Rig& src, const EvalTarget& target,
                                          const std::vector<MatrixX3f>& there, size_t expressions,
                                          const Mapping& backward) {
  const std::vector<MatrixX3f> fields(there.begin(), there.begin() + std::ptrdiff_t(expressions));
  const std::vector<MatrixX3f> target_blinks(there.begin() + std::ptrdiff_t(expressions), there.end());
  transfer::TransferOptions back_opt = transfer_options(o);
  if (back_opt.fit_lids) {
    FX_ASSIGN_OR_RETURN(back_opt.lid_fit, transfer::fit_lids(target.rig.neutral, target.rig.landmarks, target_blinks,
                                                             src.neutral, src.landmarks, backward));
  }
  if (back_opt.rigid_parts) {
    FX_ASSIGN_OR_RETURN(back_opt.rigid, transfer::find_rigid_parts(target.rig.neutral, target.rig.landmarks, there,
                                                                   src.neutral, src.landmarks, backward));
  }
  if (back_opt.lids_in_front)
    transfer::find_eye_parts_of_both(target.rig.neutral, target.rig.landmarks, src.neutral, src.landmarks,
                                     &back_opt.source_eyes, &back_opt.target_eyes);
  FX_ASSIGN_OR_RETURN(transfer::FieldsResult back, transfer::transfer_fields(target.rig.neutral, target.rig.landmarks,
                                                                             src.neutral, backward, fields, back_opt,
                                                                             o.device));
  return std::move(back.fields);
}

// `base` with each vertex that `triangle` places (>= 0) at that place on the surface (triangle,
// barycentrics, offset 0); the rest as `base` has them (regions, maps and landmarks too).
Mapping placed(const Mapping& base, const std::vector<int32_t>& triangle, const MatrixX3f& bary) {
  Mapping m = base;
  for (size_t v = 0; v < triangle.size() && v < m.source_triangle.size(); ++v)
    if (triangle[v] >= 0) {
      m.source_triangle[v] = triangle[v];
      m.bary.row(Eigen::Index(v)) = bary.row(Eigen::Index(v));
      m.offset[v] = 0;
    }
  return m;
}

// The way back of a double transfer as the inverse of the way there (`places`: each target
// vertex's triangle and barycentrics on ICT FaceKit): each ICT vertex the target's surface covers
// through them at its place on the target (mapping::invert_truth, reach 0.1 of an image's longest
// edge), `backward` for the rest (the inside of the mouth, the eyeballs: no place on the target).
constexpr float kInverseReach = 0.1f;
Mapping inverse_way_back(const Mesh& source, const Mesh& target, const std::vector<int32_t>& triangle,
                         const MatrixX3f& bary, const Mapping& backward, int64_t* covered = nullptr) {
  const mapping::TruthInverse inv = mapping::invert_truth(source, target, triangle, bary, kInverseReach);
  if (covered) *covered = inv.covered;
  return placed(backward, inv.triangle, inv.bary);
}

// Fields of ICT FaceKit carried onto `target` through a mapping built here.
Result<std::vector<MatrixX3f>> carry(const Rig& src, const Mesh& target, const Landmarks& target_lm,
                                     const std::vector<MatrixX3f>& fields, const EvalOptions& o,
                                     double* seconds = nullptr) {
  const auto t0 = Clock::now();
  const Mesh& source = src.neutral;
  const Landmarks& source_lm = src.landmarks;
  mapping::MappingReport report;
  FX_ASSIGN_OR_RETURN(Mapping m, mapping::build_mapping(source, source_lm, target, target_lm, o.transfer.mapping,
                                                        o.device, &report));
  FX_ASSIGN_OR_RETURN(const transfer::TransferOptions topt, forward_options(o, src, target, target_lm, m));
  FX_ASSIGN_OR_RETURN(transfer::FieldsResult r,
                      transfer::transfer_fields(source, source_lm, target, m, fields, topt, o.device));
  if (seconds) *seconds = seconds_since(t0);
  return std::move(r.fields);
}
}  // namespace

namespace {
// The targets of the double-transfer and openings protocols: every shared mesh, and (unless
// --quick) the remeshed persons.
Result<std::vector<const EvalTarget*>> targets_of(EvalInputs& in) {
  const std::vector<std::string>& wanted = in.options().targets;
  const bool named_person = std::any_of(wanted.begin(), wanted.end(),
                                        [](const std::string& n) { return n.rfind("person-", 0) == 0; });
  std::vector<const EvalTarget*> targets;
  FX_ASSIGN_OR_RETURN(const std::vector<EvalTarget>* shared, in.shared_targets());
  for (const EvalTarget& t : *shared) targets.push_back(&t);
  if (!in.options().quick || named_person) {
    FX_ASSIGN_OR_RETURN(const std::vector<EvalTarget>* persons, in.persons());
    for (const EvalTarget& t : *persons) targets.push_back(&t);
  }
  if (wanted.empty()) return targets;
  std::vector<const EvalTarget*> picked;
  for (const std::string& n : wanted) {
    const auto it = std::find_if(targets.begin(), targets.end(), [&](const EvalTarget* t) { return t->name == n; });
    if (it == targets.end()) {
      std::string names;
      for (const EvalTarget* t : targets) names += (names.empty() ? "" : ", ") + t->name;
      return error("no evaluation target '" + n + "' (the targets: " + names + ")");
    }
    if (std::find(picked.begin(), picked.end(), *it) == picked.end()) picked.push_back(*it);
  }
  return picked;
}
}  // namespace

Result<DoubleTransferResult> run_double_transfer(EvalInputs& in) {
  const EvalOptions& o = in.options();
  const auto t0 = Clock::now();
  FX_ASSIGN_OR_RETURN(const Rig* src, in.source());
  FX_ASSIGN_OR_RETURN(const std::vector<const EvalTarget*> targets, targets_of(in));
  std::vector<Expression> exprs = paper_expressions();
  if (o.quick) exprs = {exprs[0], exprs[5]};  // surprise (brows, lids, jaw) and smile (mouth corners)
  std::vector<MatrixX3f> fields;
  DoubleTransferResult r;
  r.device = device_name(o.device);
  for (const Expression& e : exprs) {
    FX_ASSIGN_OR_RETURN(MatrixX3f f, compose(*src, e));
    fields.push_back(std::move(f));
    r.expressions.push_back(e.name);
  }
  for (const EvalTarget* t : targets) r.targets.push_back(t->name);
  r.cells.resize(exprs.size() * targets.size());
  const MatrixX3f& S0 = src->neutral.V;
  for (size_t ti = 0; ti < targets.size(); ++ti) {
    const EvalTarget& t = *targets[ti];
    say(o, "[evaluate] double transfer: ICT FaceKit -> " + t.name + " -> back (" +
               std::to_string(t.rig.neutral.num_vertices()) + " vertices)");
    std::vector<MatrixX3f> with_blinks = fields;
    if (o.transfer.fit_lids)
      for (const char* blink : {"eyeBlink_L", "eyeBlink_R"}) {
        FX_ASSIGN_OR_RETURN(MatrixX3f f, compose(*src, Expression{blink, {{blink, 1}}}));
        with_blinks.push_back(std::move(f));
      }
    FX_ASSIGN_OR_RETURN(const Mapping* fm, in.forward_mapping(t));
    FX_ASSIGN_OR_RETURN(const Mapping* bm, in.backward_mapping(t));
    // The way there, once for the pipeline's way back and for the inverse one.
    FX_ASSIGN_OR_RETURN(const std::vector<MatrixX3f> there, carry_there(o, *src, t, with_blinks, *fm));
    FX_ASSIGN_OR_RETURN(const std::vector<MatrixX3f> back, carry_back(o, *src, t, there, fields.size(), *bm));
    // The way back through the inverse of the way there: what the target's surface costs this
    // forward mapping, whatever the backward mapping does.
    const Mapping inverse = inverse_way_back(src->neutral, t.rig.neutral, fm->source_triangle, fm->bary, *bm);
    FX_ASSIGN_OR_RETURN(const std::vector<MatrixX3f> back_inverse,
                        carry_back(o, *src, t, there, fields.size(), inverse));
    // The true correspondence both ways (remeshed persons): each person vertex at its true place
    // on ICT FaceKit (as the ground truth's oracle), and its inverse on the way back.
    std::vector<MatrixX3f> back_truth;
    if (t.has_truth) {
      int64_t covered = 0;
      const Mapping tf = placed(*fm, t.true_triangle, t.true_bary);
      const Mapping tb = inverse_way_back(src->neutral, t.rig.neutral, t.true_triangle, t.true_bary, *bm, &covered);
      say(o, "[evaluate]   and through the true correspondence (" + std::to_string(covered) + " of " +
                 std::to_string(src->neutral.num_vertices()) + " ICT vertices on the person's surface)");
      FX_ASSIGN_OR_RETURN(const std::vector<MatrixX3f> there_truth, carry_there(o, *src, t, with_blinks, tf));
      FX_ASSIGN_OR_RETURN(back_truth, carry_back(o, *src, t, there_truth, fields.size(), tb));
    }
    for (size_t ei = 0; ei < exprs.size(); ++ei) {
      const MatrixX3f Sa = S0 + fields[ei];
      const MatrixX3f F0 = head(S0, kIctFaceEnd), Fa = head(Sa, kIctFaceEnd);
      const MatrixX3f sts = procrustes_align(head(S0 + back[ei], kIctFaceEnd), Fa);
      const MatrixX3f none = procrustes_align(F0, Fa);
      DoubleCell& c = r.cells[ei * targets.size() + ti];
      c.expression = exprs[ei].name;
      c.target = t.name;
      c.e3d = e3d_percent(sts, Fa);
      c.e_disp = e_disp_percent(sts, Fa, F0);
      c.e3d_baseline = e3d_percent(none, Fa);
      c.e_disp_baseline = e_disp_percent(none, Fa, F0);
      c.e_disp_all = e_disp_percent(procrustes_align(S0 + back[ei], Sa), Sa, S0);
      c.e_disp_inverse = e_disp_percent(procrustes_align(head(S0 + back_inverse[ei], kIctFaceEnd), Fa), Fa, F0);
      if (!back_truth.empty())
        c.e_disp_truth = e_disp_percent(procrustes_align(head(S0 + back_truth[ei], kIctFaceEnd), Fa), Fa, F0);
    }
  }
  r.seconds = seconds_since(t0);
  return r;
}

// ---------------------------------------------------------------- ground truth

namespace {

struct RawShapes {  // a method's output in bench/peer's raw format
  std::vector<std::string> names;
  std::vector<MatrixX3f> positions;
  double total_s = -1, bind_s = -1;
  std::string version;
};

Result<RawShapes> read_raw(const fs::path& dir, int64_t vertices) {
  FX_ASSIGN_OR_RETURN(std::string text, io::read_file(dir / "index.json"));
  json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || j.value("format", "") != "facexfer-shapes-v1")
    return error((dir / "index.json").string() + ": not a facexfer-shapes-v1 index");
  if (j.value("vertex_count", int64_t(-1)) != vertices)
    return error((dir / "index.json").string() + ": " + std::to_string(j.value("vertex_count", int64_t(-1))) +
                 " vertices, the target has " + std::to_string(vertices));
  RawShapes r;
  r.version = j.value("method_version", "");
  if (j.contains("timings")) {
    r.total_s = j["timings"].value("total_s", -1.0);
    r.bind_s = j["timings"].value("bind_s", -1.0);
  }
  for (const auto& s : j["shapes"]) {
    const fs::path f = dir / s.value("file", "");
    FX_ASSIGN_OR_RETURN(std::string bytes, io::read_file(f));
    if (bytes.size() != size_t(vertices) * 12)
      return error(f.string() + ": " + std::to_string(bytes.size()) + " bytes, expected " +
                   std::to_string(vertices * 12));
    MatrixX3f p(vertices, 3);
    std::memcpy(p.data(), bytes.data(), bytes.size());
    if (!p.allFinite()) return error(f.string() + ": NaN or Inf");
    r.names.push_back(s.value("name", ""));
    r.positions.push_back(std::move(p));
  }
  return r;
}

// One #rows x 3 float32 file of the raw format (bench/peer/README.md), written atomically.
Status write_f32(const fs::path& file, const MatrixX3f& m) {
  return io::write_file_atomically(file, std::string(reinterpret_cast<const char*>(m.data()), size_t(m.size()) * 4));
}

Status write_raw(const fs::path& dir, const std::string& method, const Mesh& target,
                 const std::vector<std::string>& names, const std::vector<MatrixX3f>& deltas, const json& timings) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return error("cannot create " + dir.string() + ": " + ec.message());
  FX_RETURN_IF_ERROR(write_f32(dir / "rest.f32", target.V));
  json j;
  j["format"] = "facexfer-shapes-v1";
  j["method"] = method;
  j["vertex_count"] = target.num_vertices();
  j["dtype"] = "float32";
  j["units"] = "cm";
  j["rest"] = "rest.f32";
  json shapes = json::array();
  for (size_t k = 0; k < names.size(); ++k) {
    const MatrixX3f p = target.V + deltas[k];
    FX_RETURN_IF_ERROR(write_f32(dir / (names[k] + ".f32"), p));
    shapes.push_back({{"name", names[k]}, {"file", names[k] + ".f32"}});
  }
  j["shapes"] = shapes;
  if (!timings.is_null()) j["timings"] = timings;
  return io::write_file_atomically(dir / "index.json", j.dump(1));
}

// Errors of one method over the shapes, against the truth.
MethodErrors measure(const std::string& method, const Mesh& target, const std::vector<std::string>& names,
                     const std::vector<MatrixX3f>& deltas, const std::vector<MatrixX3f>& truth,
                     const std::vector<int32_t>& lips, const std::vector<char>& jaw, int64_t* left_out) {
  MethodErrors m;
  m.method = method;
  double sum_e = 0, sum_mean = 0, sum_p95 = 0;
  int64_t n_e = 0, skipped = 0;
  for (size_t k = 0; k < names.size(); ++k) {
    const MatrixX3f X = target.V + deltas[k], T = target.V + truth[k];
    ShapeError s;
    s.shape = names[k];
    s.jaw_opening = jaw[k];
    std::vector<float> d = distances(X, T);
    const ErrorStats st = stats(d);
    s.mean_mm = 10 * st.mean;
    s.p95_mm = 10 * st.p95;
    s.max_mm = 10 * st.max;
    for (int32_t v : lips) s.lip_max_mm = std::max(s.lip_max_mm, 10.0 * d[size_t(v)]);
    s.truth_max_mm = 10 * truth[k].rowwise().norm().maxCoeff();
    // A shape that moves no vertex of the target by 0.1 mm has no meaningful e_disp (a ratio of
    // float noise); it stays in the mm columns.
    if (s.truth_max_mm >= 0.1) {
      s.e_disp = e_disp_percent(X, T, target.V);
      sum_e += s.e_disp;
      ++n_e;
    } else {
      s.e_disp = std::numeric_limits<double>::quiet_NaN();
      ++skipped;
    }
    sum_mean += s.mean_mm;
    sum_p95 += s.p95_mm;
    m.max_mm = std::max(m.max_mm, s.max_mm);
    if (s.jaw_opening) m.lip_max_jaw_mm = std::max(m.lip_max_jaw_mm, s.lip_max_mm);
    m.shapes.push_back(s);
  }
  m.mean_e_disp = n_e ? sum_e / double(n_e) : 0;
  m.mean_mm = names.empty() ? 0 : sum_mean / double(names.size());
  m.p95_mm = names.empty() ? 0 : sum_p95 / double(names.size());
  if (left_out) *left_out = skipped;
  return m;
}

}  // namespace

Result<GroundTruthResult> run_groundtruth(EvalInputs& in) {
  const EvalOptions& o = in.options();
  const auto t0 = Clock::now();
  FX_ASSIGN_OR_RETURN(const Rig* src, in.source());
  FX_ASSIGN_OR_RETURN(const std::vector<EvalTarget>* persons, in.persons());
  GroundTruthResult r;
  r.device = device_name(o.device);
  r.weights = o.person_weights;
  r.offset_all_mm = in.person_offset_all_mm();
  r.offset_face_mm = in.person_offset_face_mm();
  {
    FX_ASSIGN_OR_RETURN(const Rig* p, in.person());
    r.face_scale = transfer::face_scale(src->neutral, src->landmarks, p->neutral, p->landmarks);
  }

  std::vector<size_t> shapes;
  if (o.quick) {
    FX_ASSIGN_OR_RETURN(shapes, transfer::select_shapes(*src, {"jawOpen", "mouthFunnel", "eyeBlink_L", "mouthSmile_L"}));
  } else {
    FX_ASSIGN_OR_RETURN(shapes, transfer::select_shapes(*src, {}));
  }
  std::vector<std::string> names;
  std::vector<MatrixX3f> src_fields;
  std::vector<char> jaw;
  // "Jaw-opening" shapes: those whose inner lips part by more than 2 mm in the source (the gap of
  // iBUG 62-66, upper and lower inner lip middle), measured rather than listed by name.
  const Mesh& S = src->neutral;
  auto lip_gap = [&](const MatrixX3f& V) {
    Mesh m;
    m.V = V;
    m.F = S.F;
    return double((landmark_position(m, src->landmarks.points[62]) - landmark_position(m, src->landmarks.points[66])).norm());
  };
  const double gap0 = lip_gap(S.V);
  for (size_t k : shapes) {
    names.push_back(src->names[k]);
    src_fields.push_back(src->deltas[k]);
    jaw.push_back(lip_gap(S.V + src->deltas[k]) - gap0 > 0.2);
    if (jaw.back()) r.jaw_shapes.push_back(src->names[k]);
  }

  for (const EvalTarget& t : *persons) {
    const Mesh& T = t.rig.neutral;
    GroundTruthTarget g;
    g.target = t.name;
    g.sampling = t.sampling;
    g.vertices = T.num_vertices();
    say(o, "[evaluate] ground truth: " + t.name + " (" + std::to_string(g.vertices) + " vertices), " +
               std::to_string(names.size()) + " shapes");
    std::vector<MatrixX3f> truth;
    for (const MatrixX3f& f : src_fields) truth.push_back(sample_field(S, f, t.true_triangle, t.true_bary));
    // Lip vertices: within 6 mm of one of the 20 lip landmarks (48-67), as bench/peer's lips.json.
    std::vector<int32_t> lips;
    const MatrixX3f lm = landmark_positions(T, t.rig.landmarks);
    for (Eigen::Index v = 0; v < T.num_vertices(); ++v)
      for (int l = 48; l < 68; ++l)
        if ((T.V.row(v) - lm.row(l)).norm() < 0.6f) {
          lips.push_back(int32_t(v));
          break;
        }
    g.lip_vertices = int64_t(lips.size());

    // facexfer: the whole stage, mapping built here.
    transfer::TransferOptions topt = transfer_options(o);
    topt.shapes = names;
    Rig target_rig;
    target_rig.neutral = T;
    target_rig.landmarks = t.rig.landmarks;
    double map_s = 0;
    FX_ASSIGN_OR_RETURN(const Mapping* fm, in.forward_mapping(t, &map_s));
    const auto ta = Clock::now();
    FX_ASSIGN_OR_RETURN(transfer::TransferResult ours, transfer::transfer_rig(*src, target_rig, topt, o.device, fm));
    // The mapping's time counts even when another protocol built it first.
    const double ours_s = seconds_since(ta) + map_s;
    MethodErrors fx = measure("facexfer", T, names, ours.rig.deltas, truth, lips, jaw, &g.shapes_left_out);
    fx.seconds = ours_s;
    fx.note = "mapping " + fmt("%.2f", map_s) + " s, transfer " +
              fmt("%.2f", ours.timings.transfer_ms / 1000) + " s, smoothing " +
              fmt("%.2f", ours.timings.smooth_ms / 1000) + " s on " + ours.device;
    g.methods.push_back(std::move(fx));

    {
      // The same transfer through the true correspondence (the fixture's triangle and
      // barycentrics): what is left is the displacement map, the lid fit and the smoothing, not
      // the mapping.
      const Mapping oracle = placed(*fm, t.true_triangle, t.true_bary);
      FX_ASSIGN_OR_RETURN(transfer::TransferResult orc, transfer::transfer_rig(*src, target_rig, topt, o.device, &oracle));
      MethodErrors om = measure("facexfer, true correspondence", T, names, orc.rig.deltas, truth, lips, jaw, nullptr);
      om.note = "the fixture's true triangle and barycentrics in place of the mapping's (an oracle: the error left is the displacement map's, the lid fit's (the truth's blink leaves these lids open) and the smoothing's)";
      g.methods.push_back(std::move(om));
    }
    const auto tb = Clock::now();
    FX_ASSIGN_OR_RETURN(std::vector<MatrixX3f> nn,
                        nearest_vertex_copy(S, src->landmarks, T, t.rig.landmarks, src_fields));
    MethodErrors nv = measure("nearest-vertex copy", T, names, nn, truth, lips, jaw, nullptr);
    nv.seconds = seconds_since(tb);
    nv.note = "CPU, exact nearest source vertex (all 26,719) in the canonical frame";
    g.methods.push_back(std::move(nv));

    std::vector<MatrixX3f> zero(names.size(), MatrixX3f::Zero(T.num_vertices(), 3));
    g.methods.push_back(measure("no transfer", T, names, zero, truth, lips, jaw, nullptr));

    if (!o.export_dir.empty()) {
      const fs::path dir = o.export_dir / t.name;
      std::error_code ec;
      fs::create_directories(dir, ec);  // the OBJ and landmark writers need the folder to exist
      if (ec) return error("cannot create " + dir.string() + ": " + ec.message());
      FX_RETURN_IF_ERROR(io::write_obj(T, dir / "target.obj"));
      FX_RETURN_IF_ERROR(io::write_landmarks_json(t.rig.landmarks, dir / "target.landmarks.json"));
      FX_RETURN_IF_ERROR(write_raw(dir / "truth", "ground-truth", T, names, truth, json()));
      json tim = {{"mapping_s", map_s}, {"shapes_s", seconds_since(ta)}, {"total_s", ours_s}};
      FX_RETURN_IF_ERROR(write_raw(dir / "facexfer", "facexfer", T, names, ours.rig.deltas, tim));
      // Where each target vertex lands on the source neutral (cm): the truth's place and the
      // mapping's, for analyses of the correspondence error (bench/peer/README.md).
      FX_RETURN_IF_ERROR(write_f32(dir / "truth" / "correspondence.f32", sample_field(S, S.V, t.true_triangle, t.true_bary)));
      FX_RETURN_IF_ERROR(write_f32(dir / "facexfer" / "correspondence.f32", mapping::mapped_positions(*fm, S)));
      json lj = json::array();
      for (int32_t v : lips) lj.push_back(v);
      FX_RETURN_IF_ERROR(io::write_file_atomically(dir / "truth" / "lips.json", lj.dump()));
      say(o, "[evaluate] wrote " + dir.string() + " (target.obj, truth/, facexfer/)");
    }
    const fs::path peer = o.peer_dir.empty() ? fs::path() : o.peer_dir / t.name / "surface-deform";
    if (!peer.empty() && fs::exists(peer / "index.json")) {
      FX_ASSIGN_OR_RETURN(RawShapes raw, read_raw(peer, T.num_vertices()));
      std::vector<std::string> pn;
      std::vector<MatrixX3f> pd, pt;
      std::vector<char> pj;
      for (size_t k = 0; k < names.size(); ++k) {
        auto it = std::find(raw.names.begin(), raw.names.end(), names[k]);
        if (it == raw.names.end()) continue;
        pn.push_back(names[k]);
        pd.push_back(raw.positions[size_t(it - raw.names.begin())] - T.V);
        pt.push_back(truth[k]);
        pj.push_back(jaw[k]);
      }
      MethodErrors sd = measure("Blender Surface Deform", T, pn, pd, pt, lips, pj, nullptr);
      sd.seconds = raw.total_s;
      sd.note = std::to_string(pn.size()) + " shapes read from " + peer.string() +
                (raw.version.empty() ? "" : " (" + raw.version + ")") + "; time = bind + shapes, measured by " +
                "bench/peer/surface_deform.py";
      g.methods.push_back(std::move(sd));
    } else {
      const std::string ex = o.export_dir.empty() ? "EXPORT" : o.export_dir.string();
      g.peer_hint = "Surface Deform not given. To measure it: `facexfer evaluate --protocol groundtruth --export " +
                    ex + "`, then `bench/peer/run_peer.sh --out " + ex + "/" + t.name +
                    " --source-neutral " + (o.ict_folder / "generic_neutral_mesh.obj").string() +
                    " --source-shapes " + o.ict_folder.string() + " --target " + ex + "/" + t.name +
                    "/target.obj --truth " + ex + "/" + t.name + "/truth --source-landmarks " +
                    (o.ict_folder / "vertex_indices.json").string() + " --target-landmarks " + ex + "/" + t.name +
                    "/target.landmarks.json --align similarity-unscaled --source-vertices 0-14061`, and rerun " +
                    "with `--peer " + ex + "`";
    }
    r.targets.push_back(std::move(g));
  }
  r.seconds = seconds_since(t0);
  return r;
}

// ---------------------------------------------------------------- Jeeliz

namespace {
// The Jeeliz morphs (io::kJeelizMorphNames order) and the ICT FaceKit combination set beside each.
// Sides: ICT's _L is the character's left, and so is Jeeliz's "Left" (smileLeft raises the
// character's left mouth corner); the protocol prints the displacement-weighted side of both so
// that a swapped pair shows up as opposite signs.
struct JeelizPair {
  const char* morph;
  std::vector<std::pair<std::string, float>> ict;
};
const std::vector<JeelizPair>& jeeliz_pairs() {
  static const std::vector<JeelizPair> p = {
      {"smileRight", {{"mouthSmile_R", 1}}},
      {"smileLeft", {{"mouthSmile_L", 1}}},
      {"eyeBrowLeftDown", {{"browDown_L", 1}}},
      {"eyeBrowRightDown", {{"browDown_R", 1}}},
      {"eyeBrowLeftUp", {{"browInnerUp_L", 1}, {"browOuterUp_L", 1}}},
      {"eyeBrowRightUp", {{"browInnerUp_R", 1}, {"browOuterUp_R", 1}}},
      {"mouthOpen", {{"jawOpen", 1}}},
      {"mouthRound", {{"mouthFunnel", 1}}},
      {"eyeRightClose", {{"eyeBlink_R", 1}}},
      {"eyeLeftClose", {{"eyeBlink_L", 1}}},
      // A sneer: nose wrinkled, upper lip raised.
      {"mouthNasty", {{"noseSneer_L", 1}, {"noseSneer_R", 1}, {"mouthUpperUp_L", 1}, {"mouthUpperUp_R", 1}}},
  };
  return p;
}
std::string combo_name(const std::vector<std::pair<std::string, float>>& w) {
  std::string s;
  for (const auto& [n, x] : w) s += (s.empty() ? "" : " + ") + (x == 1 ? n : fmt("%.2g ", x) + n);
  return s;
}
// Displacement-weighted mean x of a field in a face's canonical frame (+x and -x are the two
// sides of the face; the same sign for two fields means the same side).
double side_of(const MatrixX3f& canonical, const MatrixX3f& d) {
  double sx = 0, sw = 0;
  for (Eigen::Index v = 0; v < d.rows(); ++v) {
    const double w = d.row(v).norm();
    sx += w * canonical(v, 0);
    sw += w;
  }
  return sw > 0 ? sx / sw : 0;
}
}  // namespace

Result<JeelizResult> run_jeeliz(EvalInputs& in) {
  const EvalOptions& o = in.options();
  const auto t0 = Clock::now();
  FX_ASSIGN_OR_RETURN(const Rig* src, in.source());
  // The boy is read here rather than from shared_targets() so that quick mode still has it.
  const fs::path sidecar = o.landmarks_dir / "jeeliz-boy.landmarks.json";
  if (!fs::exists(sidecar))
    return error("jeeliz: no landmarks for the Jeeliz boy (expected " + sidecar.string() +
                 ", made by `facexfer landmarks`)");
  io::LoadRigOptions lo;
  lo.landmarks = sidecar;
  FX_ASSIGN_OR_RETURN(Rig boy, io::load_rig(o.data_dir / "jeeliz-boy", lo));
  JeelizResult r;
  r.target = "jeeliz-boy";
  r.device = device_name(o.device);
  std::vector<const JeelizPair*> pairs;
  for (const JeelizPair& p : jeeliz_pairs())
    if (!o.quick || std::string(p.morph) == "smileLeft" || std::string(p.morph) == "mouthOpen" ||
        std::string(p.morph) == "eyeLeftClose")
      pairs.push_back(&p);
  std::vector<MatrixX3f> fields;
  std::vector<size_t> artist;
  for (const JeelizPair* p : pairs) {
    auto it = std::find(boy.names.begin(), boy.names.end(), p->morph);
    if (it == boy.names.end()) return error(std::string("jeeliz: the boy has no morph '") + p->morph + "'");
    artist.push_back(size_t(it - boy.names.begin()));
    FX_ASSIGN_OR_RETURN(MatrixX3f f, compose(*src, Expression{p->morph, p->ict}));
    fields.push_back(std::move(f));
  }
  say(o, "[evaluate] jeeliz: ICT FaceKit -> the Jeeliz boy (" + std::to_string(boy.neutral.num_vertices()) +
             " vertices), " + std::to_string(fields.size()) + " morphs");
  FX_ASSIGN_OR_RETURN(std::vector<MatrixX3f> ours,
                      carry(*src, boy.neutral, boy.landmarks, fields, o));
  FX_ASSIGN_OR_RETURN(mapping::Similarity cf, mapping::canonical_frame(landmark_positions(boy.neutral, boy.landmarks)));
  const MatrixX3f canon = cf.apply(boy.neutral.V);
  const MatrixX3f& N = boy.neutral.V;
  for (size_t k = 0; k < pairs.size(); ++k) {
    JeelizMorph m;
    m.morph = pairs[k]->morph;
    m.ict = combo_name(pairs[k]->ict);
    const MatrixX3f& a = boy.deltas[artist[k]];
    const MatrixX3f& d = ours[k];
    m.e_disp = e_disp_percent(N + d, N + a, N);
    const double dd = double(d.cwiseProduct(d).sum());
    m.best_scale = dd > 0 ? double(d.cwiseProduct(a).sum()) / dd : 0;
    m.e_disp_scaled = e_disp_percent(N + float(m.best_scale) * d, N + a, N);
    m.artist_max = a.rowwise().norm().maxCoeff();
    m.ours_max = d.rowwise().norm().maxCoeff();
    m.side_artist = side_of(canon, a);
    m.side_ours = side_of(canon, d);
    r.mean_e_disp += m.e_disp / double(pairs.size());
    r.mean_e_disp_scaled += m.e_disp_scaled / double(pairs.size());
    r.morphs.push_back(m);
  }
  r.seconds = seconds_since(t0);
  return r;
}

// ---------------------------------------------------------------- openings

Result<OpeningsResult> run_openings(EvalInputs& in) {
  const EvalOptions& o = in.options();
  const auto t0 = Clock::now();
  FX_ASSIGN_OR_RETURN(const Rig* src, in.source());
  FX_ASSIGN_OR_RETURN(const std::vector<const EvalTarget*> targets, targets_of(in));
  // Which kGapPairs each expression closes: eyeBlink_L the character's left lids (iBUG 42-47),
  // eyeBlink_R the right ones (36-41), mouthClose the inner lips. ARKit's mouthClose is meant to be
  // used with jawOpen (it closes the lips of an open jaw): on its own the ICT shape pushes the lips
  // about 4 cm through each other, so the combination is the meaningful closed-mouth probe.
  struct Probe {
    Expression e;
    std::vector<int> pairs;
  };
  std::vector<Probe> probes = {{{"eyeBlink_L", {{"eyeBlink_L", 1}}}, {2, 3}},
                               {{"eyeBlink_R", {{"eyeBlink_R", 1}}}, {0, 1}},
                               {{"mouthClose", {{"mouthClose", 1}}}, {4, 5, 6}},
                               {{"jawOpen + mouthClose", {{"jawOpen", 1}, {"mouthClose", 1}}}, {4, 5, 6}}};
  if (o.quick) probes = {probes[0], probes[3]};  // one lid, and the lips of a mouth that closes
  std::vector<MatrixX3f> fields;
  for (const Probe& p : probes) {
    FX_ASSIGN_OR_RETURN(MatrixX3f f, compose(*src, p.e));
    fields.push_back(std::move(f));
  }
  OpeningsResult r;
  r.device = device_name(o.device);
  for (const EvalTarget* t : targets) {
    say(o, "[evaluate] openings: ICT FaceKit -> " + t->name);
    FX_ASSIGN_OR_RETURN(std::vector<MatrixX3f> out, carry_forward(in, *t, fields));
    transfer::QualityInputs qi;
    qi.source = &src->neutral;
    qi.source_landmarks = &src->landmarks;
    qi.target = &t->rig.neutral;
    qi.target_landmarks = &t->rig.landmarks;
    FX_ASSIGN_OR_RETURN(const Mapping* fm, in.forward_mapping(*t));
    qi.scale = transfer::displacement_scale(*fm);
    const std::array<bool, 3> one_lip = transfer::lip_pairs_on_one_lip(t->rig.neutral, t->rig.landmarks);
    qi.lips_on_one_lip = &one_lip;
    for (size_t k = 0; k < probes.size(); ++k) {
      const transfer::ShapeQuality q = transfer::compute_quality(qi, probes[k].e.name, fields[k], out[k]);
      if (q.gaps.size() != std::size(transfer::kGapPairs)) return error("openings: no gaps measured on " + t->name);
      // The reference: the truth, else the rig's own morph that the Jeeliz comparison pairs with
      // exactly this expression.
      std::vector<transfer::GapQuality> reference_gaps;
      std::string reference;
      if (t->has_truth) {
        reference = "truth";
        reference_gaps = transfer::compute_quality(qi, probes[k].e.name, fields[k],
                                                   sample_field(src->neutral, fields[k], t->true_triangle, t->true_bary))
                             .gaps;
      } else {
        for (const JeelizPair& p : jeeliz_pairs()) {
          const auto it = std::find(t->rig.names.begin(), t->rig.names.end(), p.morph);
          if (p.ict != probes[k].e.weights || it == t->rig.names.end()) continue;
          reference = std::string("artist's ") + p.morph;
          reference_gaps =
              transfer::compute_quality(qi, probes[k].e.name, fields[k], t->rig.deltas[size_t(it - t->rig.names.begin())])
                  .gaps;
          break;
        }
      }
      for (int pi : probes[k].pairs) {
        const transfer::GapQuality& g = q.gaps[size_t(pi)];
        OpeningRow row;
        row.target = t->name;
        row.expression = probes[k].e.name;
        row.pair = g.name;
        row.source_gap_mm = 10 * g.source_gap;  // ICT FaceKit is in cm
        row.gap = g.gap;
        row.gap_mm = g.gap * t->scale_to_mm;
        row.expected_mm = g.expected_gap * t->scale_to_mm;
        row.neutral_gap_mm = g.neutral_gap * t->scale_to_mm;
        if (size_t(pi) < reference_gaps.size()) {
          row.reference_gap_mm = reference_gaps[size_t(pi)].gap * t->scale_to_mm;
          row.reference = reference;
          row.reference_crossed = reference_gaps[size_t(pi)].crossed;
        }
        row.closes = std::abs(row.gap_mm - row.expected_mm) <= 0.5;
        row.crossed = g.crossed;
        row.unmeasurable = g.unmeasurable;
        if (pi < 4) {
          ++r.lid_rows;
          r.lid_closing += row.closes;
          r.lid_unmeasurable += !row.measurable();
        }
        r.rows.push_back(row);
      }
    }
  }
  r.seconds = seconds_since(t0);
  return r;
}

// ---------------------------------------------------------------- renderings

namespace {
std::string num(double v, const char* f = "%.2f") { return std::isfinite(v) ? fmt(f, v) : std::string("n/a"); }
json jnum(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
}  // namespace

std::string to_markdown(const DoubleTransferResult& r) {
  std::string s = "## Double transfer (the paper's Table I)\n\n";
  s += "ICT FaceKit -> target -> back onto the ICT rest shape, Procrustes-aligned (similarity) to the ICT "
       "expression, both over the ICT face part (vertices 0-9408, aligned on it: scalp, neck, eyeballs and mouth "
       "interior have no counterpart on a face-only target). Each cell: e3D % / e_disp % of facexfer, and in brackets the "
       "no-transfer baseline (the target stays neutral) e3D / e_disp. Device: " + r.device + ".\n\n";
  s += "| expression |";
  for (const std::string& t : r.targets) s += " " + t + " |";
  s += "\n|---|";
  for (size_t t = 0; t < r.targets.size(); ++t) s += "---|";
  s += "\n";
  std::vector<double> mean_e3d(r.targets.size()), mean_ed(r.targets.size()), mean_b3(r.targets.size()),
      mean_bd(r.targets.size()), mean_face(r.targets.size()), mean_truth(r.targets.size()), mean_inverse(r.targets.size());
  for (size_t e = 0; e < r.expressions.size(); ++e) {
    s += "| " + r.expressions[e] + " |";
    for (size_t t = 0; t < r.targets.size(); ++t) {
      const DoubleCell& c = r.at(e, t);
      s += " " + num(c.e3d) + " / " + num(c.e_disp) + " (" + num(c.e3d_baseline) + " / " + num(c.e_disp_baseline) + ") |";
      const double n = double(r.expressions.size());
      mean_e3d[t] += c.e3d / n;
      mean_ed[t] += c.e_disp / n;
      mean_b3[t] += c.e3d_baseline / n;
      mean_bd[t] += c.e_disp_baseline / n;
      mean_face[t] += c.e_disp_all / n;
      mean_truth[t] += c.e_disp_truth / n;  // NaN (shown as n/a) where the target has no truth
      mean_inverse[t] += c.e_disp_inverse / n;
    }
    s += "\n";
  }
  s += "| **mean** |";
  for (size_t t = 0; t < r.targets.size(); ++t)
    s += " **" + num(mean_e3d[t]) + " / " + num(mean_ed[t]) + "** (" + num(mean_b3[t]) + " / " + num(mean_bd[t]) + ") |";
  s += "\n| mean e_disp, all 26,719 vertices (aligned on all) |";
  for (size_t t = 0; t < r.targets.size(); ++t) s += " " + num(mean_face[t]) + " |";
  s += "\n| mean e_disp, the way back the inverse of the way there |";
  for (size_t t = 0; t < r.targets.size(); ++t) s += " " + num(mean_inverse[t]) + " |";
  s += "\n| mean e_disp through the true correspondence both ways |";
  for (size_t t = 0; t < r.targets.size(); ++t) s += " " + num(mean_truth[t]) + " |";
  s += "\n\nThe paper reports e3D 3.81 % (mean); the issue's target is mean e_disp <= 3 % (Surface Deform, quoted "
       "from the issue, not measured here: 14 % on a 5k target, 9 % on a 40k one). The way back the inverse of the way "
       "there: each ICT vertex that the target covers through the forward mapping at its place there (the backward "
       "mapping for the rest), so that only the target's own surface (its resolution, openings and joins) stands "
       "between the two transfers. The true correspondence (remeshed "
       "persons only): each person vertex's true place on ICT FaceKit on the way there, and on the way back each ICT "
       "vertex that the person's surface covers at its true place on it (the pipeline's mapping for the rest: inner "
       "mouth, eyeballs), the same transfer options otherwise: how the metric scores a correct mapping (its plain "
       "barycentrics mix both lips on the way back where the person has one row of vertices for the two). Time: " +
       num(r.seconds, "%.1f") + " s.\n";
  return s;
}

std::string to_markdown(const GroundTruthResult& r) {
  std::string s = "## Ground truth across topologies\n\n";
  std::string w;
  for (float x : r.weights) w += (w.empty() ? "" : ", ") + fmt("%g", x);
  s += "A new ICT person (identity modes 000-004 weighted " + w + "): mean offset from the generic neutral " +
       num(r.offset_all_mm) + " mm over all its vertices, " + num(r.offset_face_mm) +
       " mm over the face (0-9408); its face is " + num(r.face_scale, "%.3f") +
       " x the generic's (eye corners), so a transfer that scales the displacements with the face scores e_disp " +
       num(100 * std::abs(1 - r.face_scale), "%.1f") + " % against this truth before any other error. Its skin remeshed by rays; every expression known at the new vertices by "
       "the same barycentric sampling of the ICT deltas (unscaled). Errors in mm over all target vertices; "
       "e_disp % (no transfer = 100); lips: vertices within 6 mm of a lip landmark; jaw-opening shapes (inner "
       "lips part by > 2 mm in the source): ";
  for (size_t i = 0; i < r.jaw_shapes.size(); ++i) s += (i ? ", " : "") + r.jaw_shapes[i];
  s += ". Device: " + r.device + ".\n\n";
  s += "| target | sampling | vertices | method | mean e_disp % | mean of mean mm | mean p95 mm | max mm | lip max on "
       "jaw shapes mm | time s |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const GroundTruthTarget& t : r.targets) {
    for (const MethodErrors& m : t.methods)
      s += "| " + t.target + " | " + t.sampling + " | " + std::to_string(t.vertices) + " | " + m.method + " | " +
           num(m.mean_e_disp, "%.1f") + " | " + num(m.mean_mm) + " | " + num(m.p95_mm) + " | " + num(m.max_mm) +
           " | " + num(m.lip_max_jaw_mm) + " | " + (m.seconds > 0 ? num(m.seconds) : std::string("-")) + " |\n";
  }
  s += "\nTargets (issue 4): mean e_disp <= 5 %, no lip vertex off by more than 2 mm on jaw-opening shapes. "
       "Quoted from the issue (not measured here, different persons): Surface Deform 23 % (5k) / 21 % (40k), up to "
       "10 mm at the lips; nearest-vertex copy 21 % / 17 %.\n";
  for (const GroundTruthTarget& t : r.targets) {
    if (t.shapes_left_out) s += "\n" + t.target + ": " + std::to_string(t.shapes_left_out) +
                                    " shapes move no vertex by 0.1 mm and are left out of e_disp.";
    for (const MethodErrors& m : t.methods)
      if (!m.note.empty()) s += "\n" + t.target + " / " + m.method + ": " + m.note + ".";
    if (!t.peer_hint.empty()) s += "\n" + t.target + ": " + t.peer_hint + ".";
  }
  // Per shape, facexfer on each target: the worst shapes first matter most.
  s += "\n\n### Per shape (facexfer): e_disp % / max mm / lip max mm\n\n| shape |";
  for (const GroundTruthTarget& t : r.targets) s += " " + t.target + " |";
  s += "\n|---|";
  for (size_t i = 0; i < r.targets.size(); ++i) s += "---|";
  s += "\n";
  if (!r.targets.empty() && !r.targets[0].methods.empty()) {
    for (size_t k = 0; k < r.targets[0].methods[0].shapes.size(); ++k) {
      const ShapeError& e0 = r.targets[0].methods[0].shapes[k];
      s += "| " + e0.shape + (e0.jaw_opening ? " (jaw)" : "") + " |";
      for (const GroundTruthTarget& t : r.targets) {
        const ShapeError& e = t.methods[0].shapes[k];
        s += " " + num(e.e_disp, "%.1f") + " / " + num(e.max_mm, "%.1f") + " / " + num(e.lip_max_mm, "%.1f") + " |";
      }
      s += "\n";
    }
  }
  s += "\nTime: " + num(r.seconds, "%.1f") + " s.\n";
  return s;
}

std::string to_markdown(const JeelizResult& r) {
  std::string s = "## Jeeliz boy: transfer vs the artist's morphs\n\n";
  s += "e_disp % of the transferred ICT combination against the boy's own morph (no transfer = 100), and after the "
       "best scalar scale s (least squares). Side: displacement-weighted mean x in the boy's canonical frame "
       "(same sign = same side of the face). Device: " + r.device + ".\n\n";
  s += "| morph | ICT combination | e_disp % | s | e_disp % at s | max artist | max ours | side artist | side ours |\n"
       "|---|---|---|---|---|---|---|---|---|\n";
  for (const JeelizMorph& m : r.morphs)
    s += "| " + m.morph + " | " + m.ict + " | " + num(m.e_disp, "%.1f") + " | " + num(m.best_scale) + " | " +
         num(m.e_disp_scaled, "%.1f") + " | " + num(m.artist_max, "%.3g") + " | " + num(m.ours_max, "%.3g") + " | " +
         num(m.side_artist, "%+.2f") + " | " + num(m.side_ours, "%+.2f") + " |\n";
  s += "| **mean** | | **" + num(r.mean_e_disp, "%.1f") + "** | | **" + num(r.mean_e_disp_scaled, "%.1f") + "** | | | | |\n";
  s += "\nAn artist's morph is one interpretation, not a truth: this compares styles (Time: " + num(r.seconds, "%.1f") +
       " s).\n";
  return s;
}

std::string to_markdown(const OpeningsResult& r) {
  std::string s = "## Openings: lid and lip gaps\n\n";
  s += "Gap between the upper and lower landmark after the expression, on the transferred target (target units "
       "and mm; non-cm meshes brought to mm through the eye-corner distance of ICT FaceKit) vs the source's gap "
       "scaled as the mapping scales displacements (1 for faces in the same units). Target: lids within 0.5 mm "
       "of the source's. Device: " + r.device + ".\n\n";
  s += "| target | expression | pair | source mm | target neutral mm | target (units) | target mm | expected mm | "
       "within 0.5 mm | crossed | reference mm |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const OpeningRow& w : r.rows)
    s += "| " + w.target + " | " + w.expression + " | " + w.pair + " | " + num(w.source_gap_mm) + " | " +
         num(w.neutral_gap_mm) + " | " + num(w.gap, "%.4g") + " | " + num(w.gap_mm) + " | " + num(w.expected_mm) +
         " | " + (w.closes ? "yes" : "**no**") + (w.measurable() ? "" : " (" + w.unmeasurable + ")") + " | " +
         (w.crossed ? "**yes**" : "no") + " | " + num(w.reference_gap_mm) +
         (w.reference.empty() ? "" : " (" + w.reference + (w.reference_crossed ? ", crossed" : "") + ")") + " |\n";
  s += "\nreference mm: the gap a reference of the same expression leaves on that mesh: on the remeshed persons "
       "the ground truth (the source's deltas at each vertex's true place, unscaled), on a Jeeliz rig its artist's "
       "own morph (n/a: none). Neither closes to the source's gap: the generic head's blink leaves a smaller face's "
       "lids open (where the lids close as the target asks, the ground truth counts the difference as error), and "
       "an artist closes a cartoon eye in its own way: the fox's upper lid ends in front of the lower one, and the "
       "boy's blinks carry both lid landmarks 10-14 units down and out with the lid pieces, so that its gap there "
       "says little of the closure. crossed: the reference's upper landmark ends below the lower one.\n";
  s += "\nLids within 0.5 mm: " + std::to_string(r.lid_closing) + " of " + std::to_string(r.lid_rows) +
       " lid measurements";
  if (r.lid_unmeasurable > 0)
    s += " (" + std::to_string(r.lid_unmeasurable) +
         " of them with the upper and lower landmark on one triangle: it spans the opening, and the gap "
         "measured inside it says nothing of the lids)";
  s += ". Time: " + num(r.seconds, "%.1f") + " s.\n";
  return s;
}

std::string to_json(const DoubleTransferResult& r) {
  json j;
  j["protocol"] = "double";
  j["device"] = r.device;
  j["seconds"] = r.seconds;
  j["expressions"] = r.expressions;
  j["targets"] = r.targets;
  json cells = json::array();
  for (const DoubleCell& c : r.cells)
    cells.push_back({{"expression", c.expression}, {"target", c.target}, {"e3d", jnum(c.e3d)},
                     {"e_disp", jnum(c.e_disp)}, {"e3d_no_transfer", jnum(c.e3d_baseline)},
                     {"e_disp_no_transfer", jnum(c.e_disp_baseline)}, {"e_disp_all_vertices", jnum(c.e_disp_all)},
                     {"e_disp_inverse_way_back", jnum(c.e_disp_inverse)},
                     {"e_disp_true_correspondence", jnum(c.e_disp_truth)}});
  j["cells"] = cells;
  return j.dump(1);
}

std::string to_json(const GroundTruthResult& r) {
  json j;
  j["protocol"] = "groundtruth";
  j["device"] = r.device;
  j["seconds"] = r.seconds;
  j["person_weights"] = r.weights;
  j["person_offset_mm"] = {{"all", r.offset_all_mm}, {"face", r.offset_face_mm}};
  j["person_face_scale"] = r.face_scale;
  j["jaw_opening_shapes"] = r.jaw_shapes;
  json ts = json::array();
  for (const GroundTruthTarget& t : r.targets) {
    json jt = {{"target", t.target}, {"sampling", t.sampling}, {"vertices", t.vertices},
               {"lip_vertices", t.lip_vertices}, {"shapes_left_out_of_e_disp", t.shapes_left_out}};
    if (!t.peer_hint.empty()) jt["peer_hint"] = t.peer_hint;
    json ms = json::array();
    for (const MethodErrors& m : t.methods) {
      json jm = {{"method", m.method}, {"mean_e_disp", jnum(m.mean_e_disp)}, {"mean_mm", m.mean_mm},
                 {"mean_p95_mm", m.p95_mm}, {"max_mm", m.max_mm}, {"lip_max_jaw_mm", m.lip_max_jaw_mm},
                 {"seconds", jnum(m.seconds)}, {"note", m.note}};
      json sh = json::array();
      for (const ShapeError& e : m.shapes)
        sh.push_back({{"shape", e.shape}, {"e_disp", jnum(e.e_disp)}, {"mean_mm", e.mean_mm}, {"p95_mm", e.p95_mm},
                      {"max_mm", e.max_mm}, {"lip_max_mm", e.lip_max_mm}, {"truth_max_mm", e.truth_max_mm},
                      {"jaw_opening", e.jaw_opening}});
      jm["shapes"] = sh;
      ms.push_back(jm);
    }
    jt["methods"] = ms;
    ts.push_back(jt);
  }
  j["targets"] = ts;
  return j.dump(1);
}

std::string to_json(const JeelizResult& r) {
  json j;
  j["protocol"] = "jeeliz";
  j["device"] = r.device;
  j["seconds"] = r.seconds;
  j["target"] = r.target;
  j["mean_e_disp"] = jnum(r.mean_e_disp);
  j["mean_e_disp_scaled"] = jnum(r.mean_e_disp_scaled);
  json ms = json::array();
  for (const JeelizMorph& m : r.morphs)
    ms.push_back({{"morph", m.morph}, {"ict", m.ict}, {"e_disp", jnum(m.e_disp)}, {"best_scale", jnum(m.best_scale)},
                  {"e_disp_scaled", jnum(m.e_disp_scaled)}, {"artist_max", m.artist_max}, {"ours_max", m.ours_max},
                  {"side_artist", m.side_artist}, {"side_ours", m.side_ours}});
  j["morphs"] = ms;
  return j.dump(1);
}

std::string to_json(const OpeningsResult& r) {
  json j;
  j["protocol"] = "openings";
  j["device"] = r.device;
  j["seconds"] = r.seconds;
  j["lid_rows"] = r.lid_rows;
  j["lid_within_0_5_mm"] = r.lid_closing;
  j["lid_rows_unmeasurable"] = r.lid_unmeasurable;
  json rows = json::array();
  for (const OpeningRow& w : r.rows)
    rows.push_back({{"target", w.target}, {"expression", w.expression}, {"pair", w.pair},
                    {"source_gap_mm", w.source_gap_mm}, {"gap", w.gap}, {"gap_mm", w.gap_mm},
                    {"expected_mm", w.expected_mm}, {"neutral_gap_mm", w.neutral_gap_mm}, {"closes", w.closes},
                    {"crossed", w.crossed}, {"measurable", w.measurable()}, {"unmeasurable", w.unmeasurable},
                    {"reference_gap_mm", jnum(w.reference_gap_mm)}, {"reference", w.reference},
                    {"reference_crossed", w.reference_crossed}});
  j["rows"] = rows;
  return j.dump(1);
}

}  // namespace facexfer::eval
