// Lids that close in the source close on the target (issue 4). The transfer carries the source's
// displacements as they are, so a blink that moves the source's upper lid 7 mm down leaves a
// target with a wider eye open, and drives the lid of a narrower eye (the Jeeliz boy's opens
// 3.3 mm) through the lower one. The lid fit corrects the displacements around each eye so that the
// source's range of openings, from its neutral gap to its most closed one, lands on the target's
// range, from its own neutral gap to the source's closed gap (scaled): a closed source lid is a
// closed target lid, and every other shape moves the lids in proportion.
//
// Two corrections, both confined to a smooth bump around each eye (on the eye's own connected
// part, so eyeballs are left alone) and blended between the eye's outer and inner lid pair:
//  - a per-vertex scale below 1 of the carried closing shape's motion, where it drives the lid
//    past the lower one (a narrower eye): the one that brings its gap nearest the source's closed
//    gap. Every shape takes the scale's change of the closing shape in proportion to how far it
//    closes the source's lid, as it takes the move below: the closing shape is scaled whole, and
//    a shape that leaves the lid where it is (a smile's raised cheek under the eye) is carried as
//    it is, so that the way back to the source restores it;
//  - what the scale does not reach (a wider eye, or carried motion that runs across the gap
//    rather than along it, as on MediaPipe): a move of the upper lid, added after the kernel
//    (add_lid_moves) to each shape in proportion to how far it closes the source's lid, so
//    shapes that do not close it (eyeLookIn, eyeWide) are left as carried. The upper lid is the
//    part of the bump above the eye's middle line, and always the corners that carry the upper
//    lid landmarks (never those of the lower ones), wherever a coarse mesh puts them.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "cpu_reference/transfer.h"
#include "host/core/status.h"
#include "host/mapping/mapping.h"
#include "host/mesh/mesh.h"

namespace facexfer::transfer {

// The four lid pairs of kGapPairs (quality.h), in that order: right outer (37/41), right inner
// (38/40), left inner (43/47), left outer (44/46).
using LidGaps = std::array<double, 4>;

struct LidFit {
  std::vector<int32_t> vertex;  // target vertices where the closing shape is scaled (ascending)...
  std::vector<float> factor;    // ...by this (> 0), same length
  // The scale as each shape takes it, per (vertex, eye) of the eyes' bumps: what the scale
  // changes of the closing shapes of the eye's outer and inner pair there, (factor - 1) times
  // each one's carried displacement (target units), and the outer pair's share (the blend of
  // `move_outer`). A shape gets share x closure(outer) x the first plus the rest x
  // closure(inner) x the second, closure as for the moves.
  std::vector<int32_t> shrink_vertex;
  std::vector<int8_t> shrink_eye;  // 0 right, 1 left
  std::vector<float> shrink_outer;
  std::vector<Eigen::Vector3f> shrink_outer_change, shrink_inner_change;
  // Per lid pair: the factor there (1 for a pair left alone), and the source's closing shape's
  // gap on the target as carried without the fit and with it (target units; -1 when none).
  LidGaps ratio{1, 1, 1, 1};
  LidGaps carried_gap{-1, -1, -1, -1}, fitted_gap{-1, -1, -1, -1};
  // What the scale cannot reach, where the carried motion runs across the gap rather than along
  // it: per lid pair, the move of the upper lid (target units) that takes the closing shape's
  // scaled gap to the closed gap along the neutral gap's direction. A shape gets it in proportion
  // to how far it closes that pair in the source (its gap between the source's neutral and
  // closed ones), spread over the upper lid (move_vertex, move_weight) and blended between the
  // eye's two pairs (move_outer: the outer pair's share). Zero for a pair left alone.
  std::array<Eigen::Vector3f, 4> move{Eigen::Vector3f::Zero(), Eigen::Vector3f::Zero(), Eigen::Vector3f::Zero(),
                                      Eigen::Vector3f::Zero()};
  LidGaps source_neutral{-1, -1, -1, -1}, source_closed{-1, -1, -1, -1};
  std::vector<int32_t> move_vertex;
  std::vector<int8_t> move_eye;  // 0 right (pairs 0, 1), 1 left (pairs 3, 2)
  std::vector<float> move_weight, move_outer;
  bool empty() const { return vertex.empty() && move_vertex.empty(); }
};

// The fit for carrying `source_shapes` (displacement fields of `source`, each #Vs x 3) onto
// `target` through `mapping` (both faces with their 68 landmarks). Per lid pair the closing
// shape is the one of `source_shapes` with the smallest gap there, if it closes the pair below a
// quarter of its neutral gap (none: the pair is left alone). Its carried gap on the target is
// measured (the transfer's CPU reference, on that shape only), and the factor chosen that makes
// it the source's closed gap times displacement_scale(mapping) (the smallest factor that does,
// or the one that comes nearest), clamped to [0.1, 1] (it only shrinks: a wider eye closes by
// the move; lid_fit.cpp says why). An eye with one pair fitted takes its
// factor for both; an eye whose factors are within 1 % of 1 is left alone. Errors: landmarks
// missing, shapes of the wrong size, a mapping of other meshes.
Result<LidFit> fit_lids(const Mesh& source, const Landmarks& source_landmarks,
                        const std::vector<MatrixX3f>& source_shapes, const Mesh& target,
                        const Landmarks& target_landmarks, const Mapping& mapping);

// How far `field` (a displacement of `source`) closes each lid pair of the fit, 0 (not at all, or
// it opens it) to 1 (the pair's closing shape), by the gap between its landmarks in `landmarks`
// (those the fit was made with); 0 for a pair left alone.
std::array<float, 4> lid_closure(const LidFit& fit, const Mesh& source, const Landmarks& landmarks,
                                 const MatrixX3f& field);

// Adds the fit to `target_fields` (one per source field, as the transfer made them): each source
// field's closure of each lid pair (lid_closure, with `source_landmarks`), times that pair's
// scale change and move. Preconditions: the fields match the meshes the fit was made for, one
// target field per source field.
void add_lid_moves(const LidFit& fit, const Mesh& source, const Landmarks& source_landmarks,
                   const std::vector<MatrixX3f>& source_fields, std::vector<MatrixX3f>& target_fields);

}  // namespace facexfer::transfer
