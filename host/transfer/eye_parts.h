// Lids and the eyes behind them: the eyeball under each eye (a separate part that holds no
// landmark, centred on the eye) and the face's vertices in front of it, so that the quality
// report can tell a shape whose lid stays in front of the eyeball from one that drives it behind
// (in a render the eyeball then shows through the lid), and the transfer can bring it back.
//
// Why: the transfer carries the source's lid motion, and the lid fit closes a target's lid by a
// move of its upper lid (lid_fit.h), neither of which knows the target's eyeballs. On the Jeeliz
// fox, whose eyes are large caps under holes in the skin, eyeBlink_R closes the lid's landmarks
// but takes 15 lid vertices up to 0.18 eye widths behind the cap, and the closed eye shows the
// cap; its artist's blink (morph8) keeps the lid in front. The source's own shapes are the
// measure: a lid is brought back only where it goes deeper than the source's goes behind its own.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "host/mesh/mesh.h"

namespace facexfer::transfer {

class FrontSurface;  // eye_parts.cpp: the eyeball's outermost surface, gridded for lookups

struct EyeParts {
  struct Eye {
    const char* name = "";          // "right eye" (landmarks 36-41) or "left eye" (42-47)
    Eigen::Vector3f centre = Eigen::Vector3f::Zero();  // the mean of the eye's six landmarks
    // Rows: across (outer corner to inner), up (lower lid to upper), out of the face (away from
    // the eyeball). Orthonormal.
    Eigen::Matrix3f axes = Eigen::Matrix3f::Identity();
    float width = 0;                // corner to corner (mesh units)
    std::vector<int32_t> triangles; // the eyeball's triangles (ascending)
    std::vector<int32_t> vertices;  // their corners (ascending)
    // The eyeball's front surface in the neutral, kept for the shapes that leave it still (most:
    // building it per shape tripled the quality report's time).
    std::shared_ptr<const FrontSurface> neutral_front;
    std::vector<int32_t> lid;       // face vertices in front of the eyeball (ascending)
    // The face's triangles with a corner in the lid's box (below; ascending): what may cover the
    // eyeball in front of a lid vertex behind it.
    std::vector<int32_t> skin_triangles;
  };
  std::vector<Eye> eyes;            // those eyes that have an eyeball: 0, 1 or 2
  bool empty() const { return eyes.empty(); }
};

// Per eye, of the landmark-free parts (mapping::landmark_free_parts) whose centroid lies, in the
// eye's frame, within half a width of its centre across, 0.3 widths up or down (not the Jeeliz
// boy's lashes, centred 0.4-0.5 widths above) and 1.5 widths in depth, and that span less than 4
// widths across (not the head's inside of a cartoon), the one with the most vertices: ICT
// FaceKit's eyeball (not its cornea shell or caruncle), the Jeeliz boy's eye, the Jeeliz fox's
// eye cap. The lid: vertices of the face (parts with a landmark) within 1 width across and in
// depth and from 1 width below to 2 above the centre (the lid's box), over the eyeball's
// footprint (seen along the out axis) and in front of it there. Without 68 landmarks, or with
// eyes of no width: no eyes.
EyeParts find_eye_parts(const Mesh& mesh, const Landmarks& landmarks);

// Both faces' eyes for keep_lids_in_front and the quality report: the target's, and the source's
// only where the target has any (a scan has no eyeballs to hide behind, and the search reads
// every vertex of the source).
void find_eye_parts_of_both(const Mesh& source, const Landmarks& source_landmarks, const Mesh& target,
                            const Landmarks& target_landmarks, EyeParts* source_eyes, EyeParts* target_eyes);

// The eye of that name in `eyes` (null: none).
const EyeParts::Eye* find_eye(const EyeParts& eyes, const std::string& name);

// How much deeper than the source's shape takes the source's lid behind its eyeball a target's
// shape may take the target's (eye widths) before the report warns and keep_lids_in_front acts.
inline constexpr double kLidDepthMargin = 0.05;

// How far a displacement field takes an eye's lid behind its eyeball, where it shows.
struct LidDepth {
  int64_t vertices = 0;  // lid vertices more than 1 % of the eye's width behind it, uncovered
  double depth = 0;      // the deepest of them, in eye widths (0: none)
};

// Both the lid vertices and the eyeball move by `delta` (#V x 3, a field of the mesh the eye was
// found on); the eyeball's front is its outermost surface along the neutral's out axis, at each
// lid vertex's moved position across and up (off its footprint: in front). A lid vertex behind it
// counts only where no other face triangle (skin_triangles, moved) lies in front of the eyeball
// there: a lid with thickness hides its own lining, which ICT FaceKit's cheekRaiser_L takes 0.096
// eye widths behind its eyeball.
LidDepth lid_depth(const EyeParts::Eye& eye, const Mesh& mesh, const MatrixX3f& delta);

// keep_lids_in_front's spread, in eye widths. Moving the lid vertices alone opened the Jeeliz
// fox's outer lid pairs from 1.10 mm (as carried, the expected gap) to 1.48 / 1.62 mm; at 0.05
// they close to 1.16 / 1.11 mm (`facexfer evaluate --protocol openings --targets jeeliz-fox`).
inline constexpr double kLidMoveSpread = 0.05;

// Brings the lid back in front of the eyeball where a shape takes it more than 0.05 eye widths
// deeper behind it than the source's shape takes the source's (the quality report's warning):
// every lid vertex that shows the moved eyeball (lid_depth's) moves out along the eye's out axis
// to `clearance` eye widths in front of it (at 0.02 no cap shows in renders of the fox's blinks),
// and the skin around the eye (the corners of its skin_triangles) within kLidMoveSpread eye widths
// of a moved vertex, where the shape leaves them, moves as far, fading to nothing at twice that:
// the closed lid moves out as one, the lower lid with the upper that covers it. `source_eyes` /
// `source_delta`: the source's eyes and the shape's field there. An eye the source has no eyeball
// under is left alone: nothing says how deep its lid may go (carried back from a scan, whose eyes
// are holes, onto ICT FaceKit, its lids must stay as the transfer leaves them). Returns how many
// vertices moved.
int64_t keep_lids_in_front(const EyeParts& target_eyes, const Mesh& target, const EyeParts& source_eyes,
                           const Mesh& source, const MatrixX3f& source_delta, MatrixX3f& target_delta,
                           double clearance = 0.02);

}  // namespace facexfer::transfer
