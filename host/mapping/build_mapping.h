// The mapping stage's orchestration (DESIGN §3): canonical frames, classification of target
// vertices and source vertices, KNN relabel, per-region candidate lists and affine maps, and the
// projection, on the GPU (kernels/) or with the CPU reference (cpu_reference/).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "cpu_reference/project.h"
#include "host/core/device.h"
#include "host/mapping/mapping.h"
#include "host/mesh/adjacency.h"
#include "host/mesh/mesh.h"
#include "host/mesh/weld.h"

namespace facexfer::mapping {

// How a source displacement becomes a target displacement (Mapping::region_maps).
enum class DisplacementMap {
  // One rotation and scale for the whole face (displacement_frame below). The default: on the
  // ground-truth fixture (facexfer evaluate --protocol groundtruth, the true correspondence
  // given) it leaves 2 % e_disp where the per-region affine maps leave 27 %, and it is closer to
  // the Jeeliz artist morphs too (e_disp 108 against 122).
  kSimilarity,
  // The paper's per-super-triangle affine deformation term: shears and stretches each region's
  // displacement with the shape difference of its three landmarks.
  kAffine,
};

// displacement_scale values below zero.
inline constexpr double kScaleAuto = 0;     // same units when the faces' sizes are close, else the size ratio
inline constexpr double kScaleBySize = -1;  // always the size ratio
// "Auto": faces whose upper-face landmarks differ in size by less than this factor are taken to
// be in the same units, and displacements keep their length (an expression moves the lips by the
// same millimetres on a narrower face: ICT FaceKit's model adds the same expression deltas to
// every identity). Beyond it the ratio is taken as a change of units (cm against m, or a model
// made at another scale) and displacements are scaled by it.
inline constexpr double kSameUnitsMin = 0.5, kSameUnitsMax = 2.0;
// The landmarks that give the head's turn: the eye corners (36, 39, 42, 45) and the nose bridge
// (27-30), where the face sits on bone. The jaw line (0-16) and the mouth (48-67) move with the
// face's shape and tilt the estimate, and so do the brows and the lids' middles: on the
// ground-truth fixture (`facexfer evaluate --protocol groundtruth`, the far person, whose true
// turn is none) the turn from 17-47 is 1.4-1.7 degrees, from these 0.5-1.0, and mean e_disp falls
// 11.4 / 20.1 / 10.3 / 11.5 -> 11.1 / 19.8 / 9.6 / 10.9 % (5k face, 5k uniform, 40k face, 40k
// uniform); with all 68 the turn is 6 degrees.
inline constexpr std::array<int, 8> kTurnLandmarks = {27, 28, 29, 30, 36, 39, 42, 45};
// The landmarks that give the face's size: brows, nose and eyes (17-47), the upper face, whose
// spread a jaw or a mouth of another shape does not change.
inline constexpr int kSizeLandmarkFirst = 17, kSizeLandmarkLast = 47;

struct DisplacementFrame {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // source mesh axes -> target mesh axes
  double scale = 1;       // applied to displacement lengths
  // Target size / source size: the ratio of the size landmarks' RMS spreads about their centroids,
  // which is exactly inverted with the faces swapped, so that a transfer there and back scales by
  // 1. (Umeyama's least-squares scale is not: it shrinks with how badly the shapes fit, both ways,
  // and the double transfer carried the product onto faces in other units: with this ratio the
  // Jeeliz boy 12.81 -> 11.37 %, Lee Perry-Smith 6.35 -> 5.76 %, the fox 20.39 -> 15.84 %; with the
  // turn of kTurnLandmarks too, 11.19 / 5.77 / 15.75 %. Faces in the same units keep lengths.)
  double size_ratio = 1;
};

// The similarity between the two faces' landmarks (each #68 x 3, its mesh's units): rotation
// (Kabsch) of kTurnLandmarks, size ratio of the size landmarks, and scale by `scale_option` (> 0:
// that factor; kScaleAuto; kScaleBySize). Errors: wrong counts, non-finite or degenerate
// landmarks.
Result<DisplacementFrame> displacement_frame(const MatrixX3f& source_landmarks, const MatrixX3f& target_landmarks,
                                             double scale_option);

// How a target point is carried into the source before its closest source point is taken.
enum class Carry {
  // The 3D thin-plate splines of both faces' landmarks onto their midway shape, composed so that
  // the map from B to A is the inverse of the map from A to B (host/mapping/landmark_warp.h):
  // smooth across the super-triangles' edges and exact at the landmarks. The default. Against
  // the one-way spline (kThinPlateDirect), `facexfer evaluate --carry thin-plate-direct`:
  // - double transfer (there and back), mean e_disp: Jeeliz boy 17.67 -> 15.14 %, fox
  //   30.76 -> 20.42 %, Lee Perry-Smith 6.56 -> 6.23 %, MediaPipe 36.01 -> 36.05 %, the four
  //   persons 16.45 / 20.64 / 13.56 / 14.29 -> 16.53 / 20.35 / 13.34 / 14.25 %;
  // - ground truth: 11.7 / 20.3 / 10.6 / 11.5 -> 11.4 / 20.1 / 10.3 / 11.5 % (and within 0.2
  //   points on two other persons, --person-weights -3,3,-3,3,3 and 3,3,3,3,3);
  // - cost: the carry of a 40k-vertex target 7 -> 37-48 ms (two Newton steps a point).
  kThinPlate,
  // The one-way thin-plate spline from the target's landmarks onto the source's. Against the
  // paper's carry it cut the ground-truth e_disp from 15.4 / 20.9 / 15.2 / 18.0 % to
  // 11.2 / 19.2 / 11.1 / 14.0 % (the four persons), and left the double transfer onto the shared
  // meshes within 0.6 points.
  kThinPlateDirect,
  // The paper's: the point's super-triangle's affine map (outside them, blended into the
  // canonical frames' similarity, see blend_distance).
  kSuperTriangles,
};

struct MappingOptions {
  Carry carry = Carry::kThinPlate;
  DisplacementMap displacement_map = DisplacementMap::kSimilarity;
  double displacement_scale = kScaleAuto;  // > 0: a fixed factor; kScaleAuto; kScaleBySize

  // KNN relabel: an unlabelled vertex takes its neighbours' majority label once at least
  // min(knn_k, degree) of them are labelled. 2 lets the front advance one ring per pass on any
  // triangulation without waiting for a third neighbour at corners, yet ignores a single
  // neighbour reaching across a thin strip.
  int32_t knn_k = 2;
  // Normal agreement of the projection (ref::ProjectProblem::cos2 = normal_cos^2): a candidate
  // source triangle must face within acos(normal_cos) of the target normal carried into the
  // source. 0.3 (about 72 degrees) keeps the mouth socket and inner lip surfaces (facing back or
  // down) off the outer lip skin, and skin off them, while tolerating the normal noise of a
  // coarse or remeshed target; with no agreeing candidate the point takes the nearest of all.
  double normal_cos = 0.3;
  // ... unless the nearest agreeing candidate is farther than detour_factor times the nearest of
  // all plus detour_add (template units, cm), when the nearest of all wins (ref::ProjectProblem).
  double detour_factor = 2.0;
  double detour_add = 0.5;
  // Region fallback: a point whose region's candidates are all a detour by the rule above
  // (farther than detour_factor times the nearest source triangle of its class, plus
  // detour_add) takes that nearest triangle instead. Faces curve differently, so the XY
  // classification of the two meshes can put the same place in different super-triangles near
  // the silhouette; without this such a point lands on the corner of a region that does not
  // reach its place (on the ground-truth fixture: 2 % of the points, 20-58 mm off). It took
  // the mean e_disp of `facexfer evaluate --protocol groundtruth` from 11.2 / 19.2 / 11.1 / 14.0 %
  // to 10.4 / 16.7 / 10.2 / 11.4 % (the four remeshed persons), for one more projection pass.
  bool region_fallback = true;
  // Depth gate of the classification: only points with canonical z >= (the lowest landmark z of
  // that mesh) - depth_margin are classified (template units, cm; the jaw's landmarks 0 and 16
  // are the deepest, in front of the ears). Deeper points, the back of the head, the neck behind
  // the jaw and the inside of the skull, are labelled by KNN.
  double depth_margin = 3.0;
  // Points outside every super-triangle (labelled by KNN) are carried by a blend of the nearest
  // super-triangle's affine map and the plain similarity of the canonical frames, the affine
  // map's weight falling as exp(-(d / blend_distance)^2) with the point's distance d from that
  // super-triangle in the canonical XY plane, depth below the gate included (template units, cm):
  // an affine map of a small face triangle
  // extrapolated over the back of the head would amplify its shear tenfold. Their candidates are
  // all source triangles outside the source's super-triangles (a triangle with a corner that
  // classify left unlabelled), since the KNN regions of two meshes far from the face need not
  // correspond.
  double blend_distance = 2.0;
  // Tie tolerance of the projection in squared source units: (tie_relative * source bounding
  // box diagonal)^2. 1e-5 of a 40 cm head is 4 micrometres.
  double tie_relative = 1e-5;
  // Landmark target vertices are mapped exactly onto their source landmark (DESIGN §4: they take
  // their landmark's displacement). Only landmarks given as vertices (ICT FaceKit's
  // vertex_indices.json, a sidecar with vertex ids): a surface point, even one on a vertex, pins
  // nothing. On the ground-truth fixture (landmarks as closest surface points) pinning their
  // nearest corners raised the error of the true correspondence from 2.1 to 4.8 % e_disp, and
  // to 38 mm at a lip vertex that took an inner-lip landmark of the other lip.
  bool snap_landmarks = true;
  // Lip sides: a target point of an upper-lip region (face_template.h lip_side) whose source
  // triangle has a corner labelled lower lip, or the reverse, drops that corner and takes the
  // rest of the triangle's weights, renormalised (a foot point on the other lip's edge: its own
  // corners equally). Each lip then moves with its own lip only. It matters where the source's
  // lips are welded, one row of vertices serving both, and triangles span the slit: a target
  // lip point that landed on them took part of the other lip's motion (at the slit, a jaw
  // opening's whole travel). Landmark vertices keep their snap. And the region fallback (below)
  // takes for such a point the nearest triangle not wholly on the other lip (Jeeliz boy
  // 14.15 -> 13.72 %, the others within 0.04 points; Jeeliz comparison 101.6 -> 101.4 %).
  // `facexfer evaluate --protocol double`, where each target is the source on the way back,
  // mean e_disp: the four welded persons 16.53 / 20.35 / 13.34 / 14.25 -> 12.99 / 16.29 / 10.90 /
  // 10.72 %, Jeeliz boy 15.14 -> 14.15 %, MediaPipe 36.05 -> 36.35 %, Lee Perry-Smith
  // 6.23 -> 6.34 %, fox 20.42 -> 20.44 %. The ground truth, the openings and the Jeeliz
  // comparison (ICT FaceKit, lips apart, as the source) are unchanged. The same rule for the lids
  // raised the double transfer on five of the eight targets (up to 0.4 points): lips only.
  bool lip_sides = true;
  // Lip sides by the surface: where the mesh parts the lips (the mouth open in its topology, as
  // on ICT FaceKit, whose lips join only at the corners), the path along the surface from a lip
  // vertex to the other lip's inner landmarks (61-63 / 65-67) runs round a mouth corner, while
  // the XY classification can put an inner-lip vertex on the wrong lip (the lower lip's inner
  // side rises above the slit seen from the front). A vertex whose label's own inner lip is more
  // than this many times farther along the edges than the other's (within the mouth's width)
  // takes the other lip's nearest super-triangle. Where the lips are welded (one row of vertices
  // at the slit) both paths cross the weld and the ratio stays near 1: the labels stay. Where the
  // surface decides, it also decides the candidates of a lip point outside every super-triangle
  // (between the inner-lip landmarks): its lip's region, not the outside list, which holds both
  // lips' inner sides. On the demo's reconstructed face, whose mouth is a cut along the inner
  // lips, jawOpen then stretches no triangle across the lips (37.8 -> 22.0 mm largest difference
  // along an edge, at a mouth corner: tests/sfm/reconstruct_test.cpp). `facexfer evaluate
  // --protocol double`, mean e_disp: Jeeliz boy 13.72 -> 13.41 %, MediaPipe 36.35 -> 34.19 %,
  // Lee Perry-Smith 6.34 -> 6.35 %, fox 20.45 -> 20.38 %, the persons 12.99 / 16.29 / 10.94 /
  // 10.73 -> 12.69 / 15.67 / 9.69 / 9.99 %; the ground truth, the openings and the Jeeliz
  // comparison unchanged; a ratio of 3 gave 0.1-0.4 points less. Where 62 and 66 sit on one
  // lip (66 within half a mouth width of the upper inner landmarks along the edges, while the
  // quarter-way seeds of lip_seeds are farther apart: the Jeeliz boy; Lee Perry-Smith with the
  // landmarks `facexfer landmarks` finds untextured, on the upper lip's fold) those seeds stand
  // in for the inner landmarks: the boy's double transfer 13.41 -> 12.80 %, Lee Perry-Smith's
  // jawOpen with those landmarks 44 -> 8 edges stretched by over a quarter of its largest
  // displacement (tests/transfer/mouth_cut_test.cpp); every other figure of `facexfer evaluate`
  // unchanged. 0: off.
  double lip_sides_by_surface = 2.0;
  // Seam copies (host/mesh/weld.h): target vertices at one position are mapped as one vertex
  // of the welded mesh, and every copy takes its vertex's entry. Without it each piece of a
  // mesh split along its seams is labelled and projected on its own: Lee Perry-Smith as
  // Blender writes it (35,350 vertices at 8,838 places, one piece per face) took half its
  // points' labels from the nearest labelled point instead of along the surface, each copy
  // projected with its own face's normal, and the transferred morphs tore it open along every
  // edge (copies of one point up to 0.91 of a shape's largest displacement apart). Kept apart:
  // copies on the two sides of the inner lips or an eye's rim (opening_sides) that one piece of
  // the mesh holds both of (a cut there is an opening, not a seam), and a cut's sides as
  // `weld_apart` names them.
  bool weld_seams = true;
  // Target vertices that weld only with each other, never with the rest: the lower side of the
  // mouth cut of `transfer --cut-mouth` (transfer::MouthCut::lower_side), at the upper side's places.
  std::vector<int32_t> weld_apart;
  // Source seam copies: source vertices welded as this weld says (to_welded empty: none). The
  // mapping is built on the welded source, whose triangles are the source's row for row, so its
  // entries (source triangles, barycentrics) and its source counts are the source's own. Without
  // it a source rig exported in pieces (one per face, as a flat-shaded export writes it) reads as
  // many borders: ICT FaceKit split face by face gave Lee Perry-Smith's mouthSmile_R 26 % of its
  // largest displacement away from the unsplit rig's. transfer_rig welds the copies that move
  // alike in every shape of the rig (transfer_rig.h source_seams); the mapping alone, which sees
  // no shapes, does not weld the source (a copy that moves apart is a cut, not a seam).
  Weld source_weld;
  // Keep intermediate results in the report (MappingReport::detail), for tests (per target
  // vertex; with seams welded, each copy its welded vertex's; the source's, of its welded vertices).
  bool keep_detail = false;
};

struct StepTime {
  std::string name;
  double ms = 0;
};

// What the steps produced before the final Mapping (only with keep_detail).
struct MappingDetail {
  std::vector<int32_t> target_classified;  // classify labels of target vertices (-1: none)
  MatrixX3f target_classify_bary;
  std::vector<int32_t> source_classified;  // classify labels of source vertices
  std::vector<int32_t> target_labels;      // after the KNN relabel
  std::vector<int32_t> source_labels;
  std::vector<int32_t> target_class;       // 0: in a component with a landmark, 1: inner part
  std::vector<int32_t> source_class;
  ref::ProjectProblem problem;
  ref::ProjectResult projection;
  MatrixX3f target_canonical;              // #Vt x 3, target in the canonical frame
  MatrixX3f source_canonical;
};

struct MappingReport {
  std::string device;  // the Vulkan device, or "CPU reference"
  // Of the welded meshes (the seam copies below not counted); format() prints the files' counts.
  int64_t source_vertices = 0, source_triangles = 0, target_vertices = 0;
  int64_t target_classified = 0, target_by_knn = 0, target_by_nearest = 0;
  int64_t target_by_fallback = 0;  // region candidates a detour: the nearest of the class taken
  int64_t target_lip_sides_kept = 0;  // MappingOptions::lip_sides: points moved off the other lip
  // Lip points whose source triangle lies wholly on the other lip (lip_sides cannot move them):
  // on a welded target, points of the slit's row; on one whose mesh parts the lips, none should.
  int64_t target_lip_points_on_other_lip = 0;
  // MappingOptions::lip_sides_by_surface: vertices relabelled onto the other lip.
  int64_t target_lip_sides_by_surface = 0, source_lip_sides_by_surface = 0;
  int64_t target_seam_copies = 0;  // MappingOptions::weld_seams: target vertices welded to a copy
  int64_t source_seam_copies = 0;  // MappingOptions::source_weld: source vertices welded to a copy
  int64_t carry_fallbacks = 0;     // points Carry::kThinPlate could not invert (carried one way)
  int64_t source_classified = 0, source_by_knn = 0, source_by_nearest = 0;
  int32_t target_knn_passes = 0, source_knn_passes = 0;
  int64_t target_inner = 0;  // target vertices in components without a landmark
  std::vector<int64_t> points_per_region;
  std::vector<int64_t> candidates_per_region;  // source triangles in each region (both classes)
  double mean_distance = 0, max_distance = 0;  // projection distance |q - foot|, source units
  double size_ratio = 1, displacement_scale = 1;  // DisplacementFrame's
  std::vector<StepTime> steps;
  double total_ms = 0;
  MappingDetail detail;

  double coverage() const { return target_vertices ? double(target_classified) / double(target_vertices) : 0; }
  // A readable multi-line report (what `facexfer map` prints).
  std::string format(bool per_region = true) const;
};

// Builds the mapping of every target vertex onto the source surface. Preconditions checked
// (errors, not asserts): both meshes valid, 68 landmarks on each, the source has triangles, some
// target vertex lies inside the target's super-triangles. `device` nullptr = CPU reference.
// Handles any triangle soup: duplicate vertices, non-manifold edges, holes, several components,
// isolated vertices, degenerate triangles (never candidates).
Result<Mapping> build_mapping(const Mesh& source, const Landmarks& source_landmarks, const Mesh& target,
                              const Landmarks& target_landmarks, const MappingOptions& options,
                              const vk::Device* device, MappingReport* report);
Result<Mapping> build_mapping(const Rig& source, const Mesh& target, const Landmarks& target_landmarks,
                              const MappingOptions& options, const vk::Device* device, MappingReport* report);

// The parts of a mesh that hold no landmark (inner parts: separate eyeballs, teeth, tongue...):
// per vertex its part's id in [0, *count), or -1 for a vertex of a part with a landmark (the face)
// or on no triangle (a stray point). Parts are connected components with vertices at one position
// joined (welded_components at 1e-6 of the bounding box diagonal): a head exported in pieces along
// its UV seams (the Jeeliz boy: 655 pieces, 16 once welded) is one part. A landmark on a triangle
// marks the triangle's corners. `count` may be null.
std::vector<int32_t> landmark_free_parts(const Mesh& mesh, const Landmarks& landmarks, int32_t* count);

// The vertices that stand for the two lips near the slit, where the lips' sides are read along
// the surface (MappingOptions::lip_sides_by_surface, transfer::lips_parted): for each inner-lip
// landmark of the middle (61-63 upper, 67-65 lower), the vertex nearest the point a quarter of
// the way to its outer-lip landmark (50-52, 58-56), among those the surface reaches from the
// inner lips' landmarks (60-67) within two mouth widths (not a tooth nearer in space). Why not
// the inner landmarks' own vertices: where a mesh's lip rolls into the mouth, 62 and 66 can both
// sit on one lip's rim (the Jeeliz boy: one vertex for both; Lee Perry-Smith with the landmarks
// `facexfer landmarks` finds: 66 on the upper lip's fold, which dips below the slit), and the
// quarter-way points still lie on their own lips, a fraction of the lips' height from the slit.
// `parted`: whether the mesh parts the lips between the seeds: the middle lower seed (66's) more
// than half a mouth width from the upper seeds along the edges, as when the way runs round a
// mouth corner (a welded mouth joins them within a few edges). Empty lists (and not parted)
// without 68 landmarks or with the mouth corners (60, 64) at one place.
struct LipSeeds {
  std::vector<int32_t> upper, lower;  // 3 each: 61-63's, 67-65's
  bool parted = false;
};
LipSeeds lip_seeds(const Mesh& mesh, const Landmarks& landmarks, const Csr& neighbors);

// Which side of an opening each vertex lies on, for MappingOptions::weld_seams: copies weld
// only with copies of the same code. 0 away from the openings; near the mouth's inner lips
// (60-67, within a tenth of the mouth's width 60-64, plus the longest edge at the vertex: a cut
// runs along the edges between the landmarks) or an eye's rim (36-41 / 42-47, a tenth of its
// width), 2l + 1 or 2l + 2 (l: mouth 0, right eye 1, left eye 2) by whether the vertex's
// triangles lie above or below the loop (towards the nose or the brow). So the two sides of a
// cut along the inner lips (transfer --cut-mouth) or of a slit lid stay apart while a seam
// beside them welds. All 0 without 68 landmarks.
std::vector<int8_t> opening_sides(const Mesh& mesh, const Landmarks& landmarks);

// The mapping of another vertex set of the target: new vertex i takes the entry (region,
// triangle, barycentrics, offset) of vertex from[i]; everything else as it is (the landmark
// entries and the counts are the caller's to renumber).
Mapping with_target_vertices(const Mapping& mapping, const std::vector<int32_t>& from);

// Where target vertex v lands on the source: sum_k bary_k * source.V[F(t, k)] (t its triangle).
MatrixX3f mapped_positions(const Mapping& mapping, const Mesh& source);

}  // namespace facexfer::mapping
