// Sequences (the paper's on-line transfer, issue 4 item 4): a source performance as per-frame
// expression weights or as meshes of the source's topology, and the target's performance.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "host/core/status.h"
#include "host/mesh/mesh.h"

namespace facexfer::transfer {

// Per-frame weights of named shapes.
struct WeightFrames {
  std::vector<std::string> names;  // one per column of weights
  std::vector<float> times;        // seconds, #frames, increasing
  Eigen::MatrixXf weights;         // #frames x #names
  std::vector<std::string> notes;  // what the reader read off or left out, for the user (one line each)
};


// The key names are matched by: lower case, '_' '-' ' ' '.' dropped, a trailing "left"/"right"
// read as "l"/"r". So ARKit's "eyeBlinkLeft" matches ICT FaceKit's "eyeBlink_L".
std::string shape_key(const std::string& name);
// "a, b, c": names for a message or note.
std::string join_names(const std::vector<std::string>& names);

// A CSV of weights: a header row of shape names, one row per frame, comma separated (a
// semicolon or tab separator is also accepted). An optional first column gives the frame times:
//  - "time", "timestamp" or "t": seconds;
//  - "frame": frame numbers, time = frame / fps;
//  - "timecode" (Epic's Live Link Face app, the usual recorder of ARKit captures):
//    HH:MM:SS:FF or HH:MM:SS:FF.fff, FF (and its fraction) frames at the take's rate: `fps` when
//    given, else read off the largest frame number (the smallest of 24, 25, 30, 48, 50, 60, 100,
//    120 above it). Times start at 0 at the first row (a take's timecode is the time of day).
// Without one, row r is at r / fps. `fps` not given: 30, except for a timecode as above.
// Columns that carry no shape weights are left out with a note: Live Link Face's
// BlendShapeCount and its head and eye rotations (HeadYaw ... RightEyeRoll).
// Errors name the file and the line: a row with another number of fields, a field that is not a
// number or timecode, an empty header name, times not increasing, no rows, fps <= 0, a timecode
// frame number that a second at `fps` does not hold.
Result<WeightFrames> read_weights_csv(const std::filesystem::path& path, std::optional<double> fps = std::nullopt);

// The weights rearranged to `rig_names` (#frames x #rig_names), matched by shape_key; shapes
// the file does not name get weight 0. A column the rig names only as a left and a right half
// (ARKit's browInnerUp and cheekPuff; ICT FaceKit has browInnerUp_L/_R, cheekPuff_L/_R) drives
// both halves. A column of ARKit's 52 that matches no rig shape (tongueOut on ICT FaceKit, or a
// shape --shapes left out) is left out, with a note in `notes` giving its largest weight. Any
// other column that matches nothing is an error naming it, the file and the rig's shapes: a
// misspelt name would otherwise drop part of the performance unseen.
Result<Eigen::MatrixXf> weights_for(const WeightFrames& frames, const std::vector<std::string>& rig_names,
                                    const std::string& file, std::vector<std::string>* notes = nullptr);

// Every *.obj in `folder`, sorted by file name, as positions (#V x 3, io::read_obj_positions);
// each must have `num_vertices` rows (an error names the file and both counts).
Result<std::vector<MatrixX3f>> read_mesh_frames(const std::filesystem::path& folder, int64_t num_vertices,
                                                std::vector<std::string>* names = nullptr);

// Least-squares weights of each frame's displacement on the source blendshapes:
// argmin_w |sum_k w_k deltas[k] - (frame - neutral)|^2 + ridge |w|^2, with
// ridge = 1e-6 * the largest diagonal entry of the Gram matrix (keeps near-duplicate shapes
// stable). `residual`, when given, receives per frame the RMS vertex error of the fit.
Eigen::MatrixXf solve_frame_weights(const MatrixX3f& neutral, const std::vector<MatrixX3f>& deltas,
                                    const std::vector<MatrixX3f>& frames, std::vector<double>* residual = nullptr);

// Writes frame f as folder/<stem>_<f, 5 digits>.obj: `mesh` with V = mesh.V + frame_deltas[f]
// (polygons, UVs, colours kept; materials as one folder/<stem>.mtl with its images, which every
// frame names). Creates the folder. Each file is written atomically.
Status write_obj_sequence(const Mesh& mesh, const std::vector<MatrixX3f>& frame_deltas,
                          const std::filesystem::path& folder, const std::string& stem = "frame");

}  // namespace facexfer::transfer
