// The evaluation protocols of DESIGN §5 behind `facexfer evaluate` (issue 4 item 5): each a
// function returning a result struct (so tests and benchmarks call them) plus Markdown and JSON
// renderings of it. Units: the ICT FaceKit source is in cm; errors are printed in mm.
#pragma once

#include <deque>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "host/core/device.h"
#include "host/core/status.h"
#include "host/eval/metrics.h"
#include "host/mesh/mesh.h"
#include "host/transfer/transfer_rig.h"

namespace facexfer::eval {

struct EvalOptions {
  std::filesystem::path ict_folder;    // ICT FaceKit folder (generic_neutral_mesh.obj + 57 expressions)
  std::filesystem::path data_dir;      // the shared meshes (../shared/data)
  std::filesystem::path landmarks_dir; // landmark sidecars <folder>.landmarks.json (tests/data/landmarks)
  const vk::Device* device = nullptr;  // null: every kernel's CPU reference
  bool quick = false;                  // a small run for tests: few expressions, one target
  // The double transfer's and the openings' targets by name ("lee-perry-smith", "person-40k-face",
  // ...); empty: all of them. With quick, a person named here joins ICT FaceKit (quick's one
  // person, person-5k-face). A name that is no target is an error that lists them.
  std::vector<std::string> targets;
  // The far person of the ground truth: identity modes 000-004 with these weights. The issue asks
  // for "about 2 standard deviations, 12-15 mm mean offset"; at +-2 the offset is at most 9.5 mm
  // over every sign pattern (bench/peer/README.md), so the default is the +-3 pattern that lands
  // inside 12-15 mm (measured and printed by the protocol).
  std::vector<float> person_weights = {3, -3, 3, -3, -3};
  // Remeshed person sizes (vertices, approximate) of the ground truth and double transfer.
  std::vector<int> remesh_sizes = {5000, 40000};
  // Blender Surface Deform outputs (bench/peer raw format) per remeshed target:
  // peer_dir/<target name>/surface-deform/index.json. Empty: none.
  std::filesystem::path peer_dir;
  // When set, the ground truth writes each remeshed target (OBJ, landmarks, truth in the raw
  // format) under export_dir/<target name>/ so the peer can be run on exactly those inputs.
  std::filesystem::path export_dir;
  transfer::TransferOptions transfer;  // smoothing etc. (shapes and mapping options ignored per call)
  std::function<void(const std::string&)> log;  // progress lines (stderr in the CLI); may be empty
};

// A target face of the protocols: a neutral mesh with its 68 landmarks, optionally artist morphs
// (Jeeliz) or a ground truth on the ICT topology (remeshed persons).
struct EvalTarget {
  std::string name;  // "ict-facekit", "jeeliz-boy", "person-5k-face", ...
  Rig rig;           // neutral + landmarks (+ the rig's own morphs when it has them)
  double scale_to_mm = 10;  // target units to mm (cm meshes: 10); estimated from the face size otherwise
  // Ground truth (remeshed ICT persons only): each vertex's place on the ICT topology.
  bool has_truth = false;
  std::vector<int32_t> true_triangle;  // #V triangle of the ICT mesh
  MatrixX3f true_bary;                 // #V x 3
  std::string sampling;                // "face-only" or "uniform (skin, scalp included)"
};

// Inputs shared by the protocols, loaded on first use and kept (the ICT rig takes seconds).
class EvalInputs {
 public:
  explicit EvalInputs(EvalOptions options) : options_(std::move(options)) {}
  const EvalOptions& options() const { return options_; }
  // The ICT FaceKit rig (57 expressions, its landmarks).
  Result<const Rig*> source();
  // ICT FaceKit itself and every shared mesh with a landmark sidecar (the fox's placed by hand).
  Result<const std::vector<EvalTarget>*> shared_targets();
  // The far ICT person remeshed: for each size, a face-only sampling (mouth and eye openings
  // skipped) and a uniform one over face, scalp and neck. Quick: the ~5k face-only one only.
  Result<const std::vector<EvalTarget>*> persons();
  // The far person's neutral on the ICT topology, and its mean offset from the generic neutral
  // (mm) over all its vertices (as bench/peer/make_target.py measures it) and the face (0-9408).
  Result<const Rig*> person();
  double person_offset_all_mm() const { return offset_all_mm_; }
  double person_offset_face_mm() const { return offset_face_mm_; }
  // The mapping of the source onto `target` (built on options().device on first use, then kept:
  // the protocols share it). `seconds`, when given, receives the time building it took (also
  // when it comes from the cache).
  Result<const Mapping*> forward_mapping(const EvalTarget& target, double* seconds = nullptr);
  // The mapping of `target` onto the source (the way back of the double transfer), kept likewise.
  Result<const Mapping*> backward_mapping(const EvalTarget& target);
  // Changes the transfer options (smoothing) of later protocol runs; cached mappings stay (they
  // do not depend on them; options.transfer.mapping is read when a mapping is first built).
  void set_transfer_options(const transfer::TransferOptions& t) { options_.transfer = t; }

 private:
  EvalOptions options_;
  std::optional<Rig> source_, person_;
  std::optional<std::vector<EvalTarget>> shared_, persons_;
  struct CachedMapping {
    std::string name;
    Mapping mapping;
    double seconds = 0;
  };
  std::deque<CachedMapping> mappings_;  // a deque: push_back keeps pointers to earlier entries valid
  double offset_all_mm_ = 0, offset_face_mm_ = 0;
};

// ---- double transfer (the paper's Table I) ----
struct DoubleCell {
  std::string expression, target;
  // Over the ICT face part (vertices 0-9408), Procrustes-aligned on it: the part every target
  // has. Scalp, neck, eyeballs, teeth and mouth socket have no counterpart on a face-only target
  // (MediaPipe, the scan-like persons), so whatever the back transfer gives them is no measure of
  // the transfer, and aligning on them would tilt the face.
  double e3d = 0, e_disp = 0;                    // ours (%)
  double e3d_baseline = 0, e_disp_baseline = 0;  // no transfer: the target stays neutral
  double e_disp_all = 0;                         // ours over all 26,719 vertices, aligned on all
  // The same protocol through the true correspondence both ways (remeshed persons only, NaN
  // elsewhere): how the double transfer scores a correct mapping. No floor for a method: on the
  // way back the truth's plain barycentrics mix what the person's surface joins (one row of
  // vertices for both lips at the slit), which facexfer's lip sides keep apart.
  double e_disp_truth = std::numeric_limits<double>::quiet_NaN();
  // The way back through the inverse of the way there (mapping::invert_truth of the forward
  // mapping, the backward mapping where the target does not cover ICT): what the target's own
  // surface costs the forward mapping, whatever the backward one does.
  double e_disp_inverse = 0;
};
struct DoubleTransferResult {
  std::vector<std::string> expressions, targets;
  std::vector<DoubleCell> cells;  // expressions x targets, row-major by expression
  std::string device;
  double seconds = 0;
  const DoubleCell& at(size_t e, size_t t) const { return cells[e * targets.size() + t]; }
};
Result<DoubleTransferResult> run_double_transfer(EvalInputs& inputs);

// ---- ground truth across topologies ----
struct ShapeError {
  std::string shape;
  double mean_mm = 0, p95_mm = 0, max_mm = 0, e_disp = 0;
  double lip_max_mm = 0;     // over the lip vertices (within 6 mm of a lip landmark)
  double truth_max_mm = 0;   // the largest true displacement (scale of the motion)
  bool jaw_opening = false;  // the source's inner-lip gap opens by more than 2 mm
};
struct MethodErrors {
  std::string method;  // "facexfer", "nearest-vertex copy", "Blender Surface Deform", "no transfer"
  std::vector<ShapeError> shapes;
  double mean_e_disp = 0, mean_mm = 0, max_mm = 0, lip_max_jaw_mm = 0, p95_mm = 0;
  double seconds = 0;  // the method's time (facexfer: mapping + transfer + smoothing)
  std::string note;
};
struct GroundTruthTarget {
  std::string target, sampling;
  int64_t vertices = 0, lip_vertices = 0;
  std::vector<MethodErrors> methods;
  int64_t shapes_left_out = 0;  // true motion below 0.1 mm on every vertex: e_disp undefined
  std::string peer_hint;        // how to produce the Surface Deform figures when not given
};
struct GroundTruthResult {
  std::vector<float> weights;
  double offset_all_mm = 0, offset_face_mm = 0;
  // The person's face size over the generic's (eye-corner distance). The truth adds the ICT deltas
  // unscaled, so a transfer that scales displacements by the face size (as the super-triangle maps
  // do) is off by |1 - face_scale| x 100 % in e_disp before any other error.
  double face_scale = 1;
  std::vector<std::string> jaw_shapes;
  std::vector<GroundTruthTarget> targets;
  std::string device;
  double seconds = 0;
};
Result<GroundTruthResult> run_groundtruth(EvalInputs& inputs);

// ---- Jeeliz artist references ----
struct JeelizMorph {
  std::string morph, ict;   // the artist's morph and the ICT combination set beside it
  double e_disp = 0;        // ours vs the artist's (%)
  double best_scale = 0;    // s minimising sum |s d_ours - d_artist|^2
  double e_disp_scaled = 0; // e_disp of s * ours
  double artist_max = 0, ours_max = 0;  // largest displacement (target units)
  double side_artist = 0, side_ours = 0;  // displacement-weighted mean x in the canonical frame (+x: the character's left)
};
struct JeelizResult {
  std::string target;
  std::vector<JeelizMorph> morphs;
  double mean_e_disp = 0, mean_e_disp_scaled = 0;
  std::string device;
  double seconds = 0;
};
Result<JeelizResult> run_jeeliz(EvalInputs& inputs);

// ---- lid and lip openings ----
struct OpeningRow {
  std::string target, expression, pair;
  double source_gap_mm = 0;   // on the source shape
  double gap = 0;             // on the transferred target shape (target units)
  double gap_mm = 0;          // the same in mm (target units x scale_to_mm)
  double expected_mm = 0;     // the source's gap scaled by the face-size ratio
  double neutral_gap_mm = 0;  // the target's neutral gap
  // The gap a reference of the same expression leaves on this mesh: on the remeshed persons the
  // ground truth (the source's deltas at each vertex's true place, unscaled), on a Jeeliz rig its
  // artist's own morph for the expression (eyeLeftClose for eyeBlink_L, ...); NaN without one.
  // Neither closes to the source's gap: the generic head's blink leaves a smaller face's lids
  // 3-13 mm open, and the fox's artist closes its lids with the upper in front of the lower.
  double reference_gap_mm = std::numeric_limits<double>::quiet_NaN();
  std::string reference;  // "truth", "artist's eyeLeftClose", ...; empty without one
  bool reference_crossed = false;  // the reference's upper landmark ends below the lower one
  bool closes = false;        // within 0.5 mm of the expected gap (lids: the target)
  bool crossed = false;       // upper landmark ends below the lower one
  std::string unmeasurable;   // transfer::GapQuality::unmeasurable (empty: measured)
  bool measurable() const { return unmeasurable.empty(); }
};
struct OpeningsResult {
  std::vector<OpeningRow> rows;
  int64_t lid_rows = 0, lid_closing = 0, lid_unmeasurable = 0;
  std::string device;
  double seconds = 0;
};
Result<OpeningsResult> run_openings(EvalInputs& inputs);

// Renderings: a Markdown section (heading, table, notes) and a JSON object.
std::string to_markdown(const DoubleTransferResult& r);
std::string to_markdown(const GroundTruthResult& r);
std::string to_markdown(const JeelizResult& r);
std::string to_markdown(const OpeningsResult& r);
std::string to_json(const DoubleTransferResult& r);
std::string to_json(const GroundTruthResult& r);
std::string to_json(const JeelizResult& r);
std::string to_json(const OpeningsResult& r);

// Helpers the benchmarks share.
// The far person's skin resampled by rays to about `vertices` vertices (a probe grid measures the
// hit rate first): face-only (ICT face part, mouth and eye openings skipped) or uniform over
// face, scalp and neck. Landmarks placed at the person's own landmark positions; the truth
// (ICT triangle + barycentrics) kept.
Result<EvalTarget> remeshed_person(const Rig& person, int vertices, bool uniform, uint32_t seed = 1);
// The ICT skin part (face, head and neck: vertices 0-11247) and the face part (0-9408).
constexpr int32_t kIctSkinEnd = 11248, kIctFaceEnd = 9409;
// Each row of `field` (#V x 3, a per-vertex field of `mesh`) sampled at (triangle, bary).
MatrixX3f sample_field(const Mesh& mesh, const MatrixX3f& field, const std::vector<int32_t>& triangle,
                       const MatrixX3f& bary);
// The nearest-vertex copy baseline: each target vertex takes the displacement of the nearest
// source vertex after the canonical alignment of both faces (landmark similarity), rotated into
// the target's frame (not scaled: a copy). `fields` #Vs x 3 each.
Result<std::vector<MatrixX3f>> nearest_vertex_copy(const Mesh& source, const Landmarks& source_landmarks,
                                                   const Mesh& target, const Landmarks& target_landmarks,
                                                   const std::vector<MatrixX3f>& fields);

}  // namespace facexfer::eval
