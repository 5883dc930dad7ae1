// The transfer stage end to end (DESIGN §4): every expression of a source rig onto a target
// face through a mapping, smoothed, with a quality report. The library function behind
// `facexfer transfer`, and what evaluate, the benchmarks and the demo call.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "cpu_reference/tv_smooth.h"
#include "host/core/device.h"
#include "host/mapping/build_mapping.h"
#include "host/mapping/mapping.h"
#include "host/mesh/mesh.h"
#include "host/transfer/lid_fit.h"
#include "host/transfer/quality.h"
#include "host/transfer/eye_parts.h"
#include "host/transfer/rigid_parts.h"
#include "host/transfer/tear_fill.h"

namespace facexfer::transfer {

struct TransferOptions {
  std::vector<std::string> shapes;  // names of the source shapes to transfer; empty = all, in rig order
  // Run tv_smooth on the transferred fields (landmarks fixed). Off by default: the smoothing hid
  // the seams of the per-region affine maps (mapping::DisplacementMap::kAffine); with the
  // default single similarity the field has none, and on the ground-truth fixture (`facexfer
  // evaluate --protocol groundtruth --smooth`) it raised e_disp even with the true
  // correspondence (from 2.1 to 5.9 % on person-5k-face).
  bool smooth = false;
  ref::TvSmoothOptions smoothing;   // its options; smoothing.iterations steps are run
  bool quality = true;              // compute the per-shape quality report
  bool keep_unsmoothed = false;     // also return the fields before smoothing
  mapping::MappingOptions mapping;  // used when no mapping is given
  // Fit the lids (lid_fit.h): transfer_rig* computes the fit from the rigs (the closing shapes
  // among all the source's shapes) unless `lid_fit` is already given. transfer_fields, which sees
  // fields rather than rigs, applies `lid_fit` as given (empty: none). On by default: with it a
  // lid the source closes closes on every shared mesh and on the persons (35 of 36 lid gaps
  // within 0.5 mm of the source's in `facexfer evaluate --protocol openings --no-lids-in-front`,
  // 5 without the fit; 35 too with the lids kept in front, below; the miss is person-5k-face's left
  // inner pair, 8.1 mm for 1.3, whose landmark's triangle spans from the eye's corner to 10 mm
  // above it, past what the move may reach). The ground-truth
  // persons' own blink (ICT's delta on a wider eye) does not close their lids, so there it costs
  // mean e_disp 10.3 -> 11.7 / 16.7 -> 20.3 / 10.2 -> 10.6 / 11.3 -> 11.5 % (5k face, 5k uniform,
  // 40k face, 40k uniform), and the double transfer 0.3-2 points (Lee Perry-Smith 5.89 -> 6.56 %).
  bool fit_lids = true;
  LidFit lid_fit;
  // Fill the displacements where the mapping tears (tear_fill.h), after the transfer kernel and
  // before any smoothing. On by default. Flipped triangles summed over the 57 shapes (`facexfer
  // transfer`, with and without --no-fill-tears): person-40k-face 3,252 -> 2,066, person-40k-
  // uniform 1,765 -> 837, Lee Perry-Smith 684 -> 541, Jeeliz boy 2,207 -> 1,039. Mean e_disp on
  // the ground truth 10.4 -> 10.3 % (person-5k-face), 11.4 -> 11.3 % (40k uniform); double
  // transfer lower on every shared mesh (Lee Perry-Smith 6.08 -> 5.89 %, fox 30.8 -> 28.8 %);
  // lid and lip gaps as without it (13 of the openings within 0.5 mm either way). Measured in
  // session 5, before the lid fit was on by default.
  bool fill_tears = true;
  TearFillOptions tear_fill;
  // Rigid parts (rigid_parts.h): transfer_rig* finds them from the rigs unless `rigid` is already
  // given; transfer_fields applies `rigid` as given (empty: none), after the tear fill and before
  // any smoothing. On by default.
  bool rigid_parts = true;
  RigidParts rigid;
  // Lids in front of the eyes (eye_parts.h): where a shape takes a lid deeper behind the
  // target's eyeball than the source's shape takes the source's (by more than 0.05 eye widths),
  // the lid vertices that show the eyeball move out to 0.02 eye widths in front of it.
  // transfer_rig* finds both faces' eyes unless `target_eyes` is already given; transfer_fields
  // applies them as given (none: nothing moves), last, after the tear fill. On by default. Only
  // faces with separate eyeballs change: the Jeeliz fox (16 shapes; as carried its blinks took
  // the lid 0.18 eye widths behind its eye caps, which showed through the closed lid) and the
  // Jeeliz boy (PupilDilate_L/R). ICT FaceKit onto itself, Lee Perry-Smith, MediaPipe and the
  // persons are untouched. Cost: the fox's outer lid pairs close to 1.16 / 1.11 mm for the
  // source's 0.98 (1.10 as carried and expected), the lid moved out as one: 35 of 36 lid gaps within 0.5 mm
  // in `facexfer evaluate --protocol openings`, as with --no-lids-in-front.
  bool lids_in_front = true;
  EyeParts source_eyes, target_eyes;
};

struct TransferTimings {  // wall-clock milliseconds of each stage (uploads and downloads included)
  double mapping_ms = 0, pack_ms = 0, transfer_ms = 0, smooth_ms = 0, quality_ms = 0, total_ms = 0;
};

struct TransferResult {
  Rig rig;          // the target's neutral mesh (UVs, colours, polygons, groups kept) + the shapes + landmarks
  Mapping mapping;  // the mapping used (built or given)
  std::vector<MatrixX3f> unsmoothed;  // when keep_unsmoothed: the fields before smoothing
  std::vector<double> energy_before, energy_after;  // smoothing energy per shape (empty when not smoothed)
  std::vector<ShapeQuality> quality;  // per shape, when options.quality
  LidFit lid_fit;                     // the lid fit applied (empty: none), for later frames
  RigidParts rigid;                   // the rigid parts applied (empty: none), for later frames
  EyeParts source_eyes, target_eyes;  // the faces' eyes (TransferOptions::lids_in_front), for later frames
  int64_t lid_vertices_moved = 0;     // lid vertex moves out in front of the eyes, summed over the shapes
  int64_t lid_shapes_moved = 0;       // shapes with any
  int64_t torn_vertices = 0;          // target vertices the tear fill filled
  TransferTimings timings;
  std::string device;  // what ran the kernels: the Vulkan device's name or "CPU reference"
  mapping::MappingReport mapping_report;  // when the mapping was built here
  bool mapping_built = false;
};

// Called between steps: stage ("mapping", "transfer", "smoothing", "quality"), done, total.
using ProgressFn = std::function<void(const std::string& stage, size_t done, size_t total)>;

// Indices into source.names of `names` (all when empty), in the order asked. A name the rig does
// not have as it is spelt is matched as --frames matches a CSV's columns (shape_key, sequence.h:
// ARKit's eyeBlinkLeft is ICT FaceKit's eyeBlink_L), when one shape matches; ARKit's browInnerUp
// and cheekPuff pick both halves of a rig that has them as halves (browInnerUp_L, browInnerUp_R).
// Errors name the unknown shape and list the rig's shapes; a shape asked for twice (by either
// spelling) is an error.
Result<std::vector<size_t>> select_shapes(const Rig& source, const std::vector<std::string>& names);

// The target landmarks a result carries: `target_landmarks` when given, else the mapping's
// pinned landmark vertices when they cover all 68, else none.
Landmarks result_landmarks(const Mapping& mapping, const Landmarks& target_landmarks);

// Transfers displacement fields of the source (each #Vs x 3) through `mapping`: the transfer
// kernel, then (options.smooth) the smoother with the mapping's landmark vertices fixed.
// `device` null runs the CPU reference. Returns one #Vt x 3 field per input; `before`, when not
// null, receives the unsmoothed fields, and `energy_before/after` the smoothing energies.
// This is also the on-line path of sequences: a frame's displacement goes through here.
struct FieldsResult {
  std::vector<MatrixX3f> fields, unsmoothed;
  std::vector<double> energy_before, energy_after;
  double pack_ms = 0, transfer_ms = 0, smooth_ms = 0;
  int64_t torn_vertices = 0;  // target vertices the tear fill filled (0: none, or off)
  int64_t lid_vertices_moved = 0, lid_shapes_moved = 0;  // TransferOptions::lids_in_front
};
Result<FieldsResult> transfer_fields(const Mesh& source, const Landmarks& source_landmarks, const Mesh& target,
                                     const Mapping& mapping, const std::vector<MatrixX3f>& fields,
                                     const TransferOptions& options, const vk::Device* device,
                                     const ProgressFn& progress = {});

// The source's seam copies (weld.h) that move alike: vertices at one position whose
// displacements are equal in every shape of `source` (a rig exported in pieces along its UV
// seams, hard edges or faces). Copies that any shape moves apart (the two sides of a cut that
// coincide at rest) stay apart. transfer_rig builds its mapping with it (MappingOptions::source_weld).
Weld source_seams(const Rig& source);

// The rig transfer with a given mapping (validated against both meshes: a mapping of another
// target is an error naming both vertex counts). `mapping_name` names it in messages.
Result<TransferResult> transfer_rig_with_mapping(const Rig& source, const Rig& target, Mapping mapping,
                                                 const TransferOptions& options, const vk::Device* device,
                                                 const ProgressFn& progress = {},
                                                 const std::string& mapping_name = "the mapping");

// The whole stage: builds the mapping (mapping::build_mapping; both faces need their 68
// landmarks, source.landmarks and target.landmarks) unless `precomputed` is given, then
// transfer_rig_with_mapping. `device` null runs every kernel's CPU reference. The target's own
// blendshapes, if any, are not carried over: the result holds the transferred shapes only
// (target_shapes.h puts them beside it, as `facexfer transfer` does).
Result<TransferResult> transfer_rig(const Rig& source, const Rig& target, const TransferOptions& options,
                                    const vk::Device* device, const Mapping* precomputed = nullptr,
                                    const ProgressFn& progress = {});

}  // namespace facexfer::transfer
