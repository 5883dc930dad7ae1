// The quality report of a transfer, per shape: what a user should look at without opening each
// shape (issue 4 item 3). Plain functions of the meshes and displacements, no GPU.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "host/mapping/mapping.h"
#include "host/mesh/mesh.h"

namespace facexfer::transfer {

struct EyeParts;    // eye_parts.h
struct LidFit;      // lid_fit.h
struct RigidParts;  // rigid_parts.h

// The landmark pairs whose gap is measured: upper lid / lower lid, upper inner lip / lower inner
// lip (iBUG 68 indices).
struct LandmarkPair {
  const char* name;
  int upper, lower;
};
inline constexpr LandmarkPair kGapPairs[] = {
    {"right lid outer", 37, 41}, {"right lid inner", 38, 40}, {"left lid inner", 43, 47},
    {"left lid outer", 44, 46},  {"lips left", 61, 67},        {"lips middle", 62, 66},
    {"lips right", 63, 65}};

struct GapQuality {
  std::string name;
  int upper = 0, lower = 0;
  double gap = 0;                 // |upper - lower| on the target shape (target units)
  double neutral_gap = 0;         // the same on the target neutral
  double source_gap = 0;          // |upper - lower| on the source shape (source units)
  double source_neutral_gap = 0;  // the same on the source neutral (source units)
  double expected_gap = 0;        // source_gap * scale: what the target's gap should be (target units)
  double signed_gap = 0;          // (upper - lower) . up on the target shape: < 0 means upper below lower
  double source_signed_gap = 0;   // the same on the source (source units)
  bool crossed = false;           // the target's upper landmark ends below the lower one
  bool crossed_in_source = false; // ... and the source's (then the target only follows it)
  // Why the gap is not measured, empty when it is: kOnOneTriangle (below) when the pair's two
  // target landmarks lie on one triangle (or one on a corner of the
  // other's): that triangle spans the opening, so the gap measured inside it says nothing of how
  // far the lips or lids part (two coincident points never part at all). A closed mouth's inner
  // lip landmarks on a remeshed face (person-40k-face: 61/67 and 62/66), the Jeeliz boy's closed
  // lips. Also false for a lip pair whose two landmarks the surface puts on one lip
  // (QualityInputs::lips_on_one_lip): kOnOneLip. Such a pair gives no warnings.
  std::string unmeasurable;
  bool measurable() const { return unmeasurable.empty(); }
};
inline constexpr const char* kOnOneTriangle = "landmarks on one triangle";
inline constexpr const char* kOnOneLip = "landmarks on one lip";

// An eye whose lid the shape takes behind the parts under it (eye_parts.h), beside what the
// source's shape does to its own (0 where the source has no parts under that eye: then there is
// nothing to compare with, and no warning).
struct LidBehindEye {
  std::string eye;            // "right eye", "left eye"
  int64_t vertices = 0;       // lid vertices more than 1 % of the eye's width behind
  double depth = 0;           // the deepest, in eye widths
  double source_depth = 0;    // the same on the source's shape
};

struct ShapeQuality {
  std::string name;
  int64_t flipped_triangles = 0;   // target triangles whose normal turns > 90 deg from the neutral's
  int64_t flipped_small = 0;       // ... of them below QualityInputs::small_triangle_area
  int64_t source_flipped = 0;      // the same count on the source shape
  double max_displacement = 0;     // largest |d| on the target (target units)
  double source_max_displacement = 0;  // largest |delta| on the source (source units)
  // Largest |delta| on the source vertices the mapping reaches (QualityInputs::source_reached;
  // the source's largest without it). The ratio is taken against this one: what is carried.
  double source_reached_max_displacement = 0;
  double displacement_ratio = 0;   // max_displacement / (source_reached_max * scale * factor there); 1 = in proportion
  std::vector<GapQuality> gaps;    // one per kGapPairs entry; empty without landmarks on both sides
  std::vector<LidBehindEye> lids_behind;  // per target eye with parts under it (QualityInputs::target_eyes)
  std::vector<std::string> warnings;  // why the shape needs a look; empty = looks fine
  std::vector<std::string> notes;     // what the user should know but cannot fix (no look needed)
};

// Everything compute_quality needs, by reference.
struct QualityInputs {
  const Mesh* source = nullptr;           // source neutral
  const Landmarks* source_landmarks = nullptr;
  const Mesh* target = nullptr;           // target neutral
  const Landmarks* target_landmarks = nullptr;
  double scale = 1.0;                     // the mapping's displacement_scale (below)
  // The lid fit the transfer ran with (null: none). The largest displacement is expected at the
  // source's times scale times the fit's factor at its vertex as the shape takes it (in
  // proportion to its closure of the lid): a blink the fit scales by 0.46 onto a narrower eye is
  // in proportion, not a warning. A fitted lid pair's gap is expected to
  // travel the target's own range, from its neutral gap to the source's closed one (scaled), in
  // proportion to how far the shape closes the source's: a 3.3 mm eye that a blink closes has
  // changed by 3.2 mm, not by the source's 7.6.
  const LidFit* lid_fit = nullptr;
  // Per source vertex, non-zero where the mapping reaches it (a corner of a source triangle some
  // target vertex lies on: reached_source_vertices). Null: every vertex. A shape that moves only
  // what no target vertex maps to (ICT FaceKit's PupilDilate moves its irises; a scan has no
  // eyeballs) carries nothing: that is a note, not a displacement ratio of 1e-6 to look at.
  const std::vector<uint8_t>* source_reached = nullptr;
  // Per lip pair of kGapPairs (lips left, middle, right): true where the target's surface puts
  // both of its landmarks on one lip (lip_pairs_on_one_lip). Null: none.
  const std::array<bool, 3>* lips_on_one_lip = nullptr;
  // Flipped target triangles of a smaller neutral area (target units squared) are counted but
  // make no warning, only a note (small_triangle_area: a tenth of the median). A scan's eye and
  // mouth corners hold folds of tiny triangles that flip under a glance: on Lee Perry-Smith
  // eyeLookIn_R flips 14, all under 4 % of the median triangle's area, moving at most 0.037 units
  // (under 6 % of the mouth's width). 0: every flip counts.
  double small_triangle_area = 0;
  // The eyes' parts of each face (find_eye_parts; null: not checked). A lid the shape takes more
  // than 0.05 eye widths deeper behind the target's eyeball than the source's shape takes the
  // source's is a warning: in a render the eyeball shows through it.
  const EyeParts* source_eyes = nullptr;
  const EyeParts* target_eyes = nullptr;
};

// A tenth of the median area of the mesh's non-degenerate triangles (0 without any).
double small_triangle_area(const Mesh& mesh);

// For the lip pairs of kGapPairs (61/67, 62/66, 63/65), whether the mesh's surface puts both
// landmarks of the pair on one lip: where the mesh parts the lips between the quarter-way seeds
// of mapping::lip_seeds (LipSeeds::parted), each landmark's vertex
// (landmark_vertex) is on the lip whose seeds are more than twice nearer along the edges. Lee
// Perry-Smith with the landmarks `facexfer landmarks` finds: 61/67 and 62/66 on the upper lip's
// fold, which dips below the slit; the gap between them stays shut when the jaw opens, though
// the mouth opens below them. All false on a welded mouth (the surface tells no sides) and
// without 68 landmarks.
std::array<bool, 3> lip_pairs_on_one_lip(const Mesh& mesh, const Landmarks& landmarks);

// The source vertices `mapping` reaches (see QualityInputs::source_reached): #Vs entries. The
// vertices of `rigid`'s parts other than their anchors carry their part's motion, not that of
// where they land, and reach nothing (null: none): the Jeeliz fox's eyeballs stand still with
// ICT FaceKit's, and the iris that 38 of their 209 vertices land on is not what they carry.
std::vector<uint8_t> reached_source_vertices(const Mapping& mapping, const Mesh& source,
                                             const RigidParts* rigid = nullptr);

// The report of one shape: `source_delta` #Vs x 3 and `target_delta` #Vt x 3.
// Up axis of each face: from the chin (8) to the middle of the eyes (36-47), made orthogonal to
// the eye line (36 -> 45). A gap "crosses" when the signed gap is below -1 % of the eye line's
// length (so touching lips are not counted). Warnings: flipped triangles beyond the source's
// (more than source + 10 % + 2, not counting QualityInputs::small_triangle_area's: a note then);
// a displacement ratio outside [0.5, 2]; a crossing that the source does not have; a gap that
// closes in the source (below 10 % of the source neutral's, or 2 % of the eye line, from a
// neutral gap of at least 2 % of the eye line) but stays above 25 % of the target neutral's; a gap whose change from the neutral differs from the
// source's change (scaled) by more than half of it and by more than 5 % of the eye line (a mouth
// that does not open, a lid that does not follow). Gap warnings only for measurable pairs.
ShapeQuality compute_quality(const QualityInputs& in, const std::string& name, const MatrixX3f& source_delta,
                             const MatrixX3f& target_delta);

// A size ratio of the two faces: the distance between the outer eye corners (36, 45) on the
// target over that on the source, when both have landmarks; else the bounding-box diagonal ratio.
double face_scale(const Mesh& source, const Landmarks& source_landmarks, const Mesh& target,
                  const Landmarks& target_landmarks);

// The factor a mapping scales displacement lengths by: the median over its regions of
// cbrt(|det A_r|) (one value for all regions with the default similarity, host/mapping/
// build_mapping.h). What the quality report expects a target's gaps and largest displacement to
// be scaled by; 1 for a mapping without maps.
double displacement_scale(const Mapping& mapping);

// The report as JSON text (an object {"shapes": [...]}), and a fixed-width table for stderr.
std::string quality_json(const std::vector<ShapeQuality>& report);
std::string quality_table(const std::vector<ShapeQuality>& report);

}  // namespace facexfer::transfer
