// Lids and the eyes behind them: the separate parts under each eye (an eyeball, a cornea shell:
// parts that hold no landmark, centred on the eye) and the face's vertices in front of them, so
// that the quality report can tell a shape whose lid stays in front of the eyeball from one that
// drives it behind (in a render the eyeball then shows through a closed lid).
//
// Why: the transfer carries the source's lid motion, and the lid fit closes a target's lid by a
// move of its upper lid (lid_fit.h), neither of which knows the target's eyeballs. On the Jeeliz
// fox, whose eyes are large caps under holes in the skin, eyeBlink_R closes the lid's landmarks
// but drives 28 lid vertices up to 0.20 eye widths behind the cap, and the eye looks open; its
// artist's blink (morph8) keeps the lid in front. ICT FaceKit's own lids dip up to 0.05 eye
// widths into its eyeball in eyeLookDown, so the report compares each shape with the source's.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "host/mesh/mesh.h"

namespace facexfer::transfer {

class FrontSurface;  // eye_parts.cpp: the parts' outermost surface, gridded for lookups

struct EyeParts {
  struct Eye {
    const char* name = "";          // "right eye" (landmarks 36-41) or "left eye" (42-47)
    Eigen::Vector3f centre = Eigen::Vector3f::Zero();  // the mean of the eye's six landmarks
    // Rows: across (outer corner to inner), up (lower lid to upper), out of the face (away from
    // the parts). Orthonormal.
    Eigen::Matrix3f axes = Eigen::Matrix3f::Identity();
    float width = 0;                // corner to corner (mesh units)
    std::vector<int32_t> triangles; // the parts' triangles (ascending)
    std::vector<int32_t> vertices;  // their corners (ascending)
    // The parts' front surface in the neutral, kept for the shapes that leave them still (most:
    // building it per shape tripled the quality report's time).
    std::shared_ptr<const FrontSurface> neutral_front;
    std::vector<int32_t> lid;       // face vertices in front of the eyeball (ascending)
    std::vector<int32_t> skin_triangles;  // the face's triangles with a corner in `lid` (ascending)
  };
  std::vector<Eye> eyes;            // those eyes that have parts behind them: 0, 1 or 2
  bool empty() const { return eyes.empty(); }
};

// Per eye, the landmark-free parts (mapping::landmark_free_parts) whose centroid lies, in the
// eye's frame, within half a width of its centre across, 0.3 widths up or down (not the Jeeliz
// boy's lashes, centred 0.4-0.5 widths above) and 1.5 widths in depth, and that span less than 4
// widths across (not the head's inside of a cartoon); ICT FaceKit: its eyeball, cornea and
// caruncle, the Jeeliz boy: its eye and pupil, the Jeeliz fox: its eye cap. The lid: vertices of the
// face (parts with a landmark) within 1 width across and in depth and from 1 width below to 2
// above the centre, over the parts' footprint (seen along the out axis) and in front of their
// front surface there. Without 68 landmarks, or with eyes of no width: no eyes.
EyeParts find_eye_parts(const Mesh& mesh, const Landmarks& landmarks);

// How far a displacement field takes an eye's lid behind its parts.
struct LidDepth {
  int64_t vertices = 0;  // lid vertices more than 1 % of the eye's width behind
  double depth = 0;      // the deepest, in eye widths (0: none behind)
};

// Both the lid vertices and the parts move by `delta` (#V x 3, a field of the mesh the eye was
// found on); the front surface is the parts' outermost along the neutral's out axis, at each lid
// vertex's moved position across and up. A lid vertex off the moved parts' footprint is in front.
LidDepth lid_depth(const EyeParts::Eye& eye, const Mesh& mesh, const MatrixX3f& delta);

// Brings the lid back in front of the eye's parts where a shape takes it deeper behind them than
// the source's shape takes the source's (the quality report's warning, QualityInputs): every lid
// vertex behind the moved parts' front surface moves out along the eye's out axis to `clearance`
// eye widths in front of it (0.05: at 0.02 the fox's cap still showed between the moved vertices'
// triangles in a render of its blink). `source_eyes` / `source_delta`: the source's eyes and the
// shape's field there. An eye the source has no parts under is left alone: nothing says how deep
// its lid may go (ICT FaceKit's own blink takes its lid 0.08 eye widths behind its cornea, which
// the lid hides; carried back from a scan, whose eyes are holes, it must stay so). Returns how
// many vertices moved.
int64_t keep_lids_in_front(const EyeParts& target_eyes, const Mesh& target, const EyeParts& source_eyes,
                           const Mesh& source, const MatrixX3f& source_delta, MatrixX3f& target_delta,
                           double clearance = 0.05);

}  // namespace facexfer::transfer
