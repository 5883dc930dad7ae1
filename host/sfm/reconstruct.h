// Stage 1 of facexfer (DESIGN §2): a video of a face to its 3D rest shape, on the CPU.
//
//   frames (OpenCV) -> 68 landmarks per frame (dlib) -> neutral frames and the reference frame
//   (Procrustes against the landmark model) -> face mask -> dense tracks (DIS optical flow with a
//   forward-backward check) -> rigid factorization (Tomasi-Kanade, weak perspective) -> Delaunay
//   mesh with vertex colours and the 68 landmarks as vertices.
//
// This header is OpenCV- and dlib-free so that any command (`reconstruct`, `demo`) can call the
// stage as a function.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "host/core/status.h"
#include "host/mesh/mesh.h"

namespace facexfer::sfm {

struct ReconstructOptions {
  // Frames: every `stride`-th from `start`, at most `max_frames` (0 = all). Frames larger than
  // `max_side` px are downscaled first (0 = never); everything in pixels is at that size.
  int start = 0;
  int stride = 2;
  int max_frames = 0;
  int max_side = 720;

  // Landmarks: the dlib shape predictor model; the face detector runs every `detect_every`-th used
  // frame (1 = every frame), in between the predictor refits inside the box carried over from the
  // previous frame's landmarks (dlib's detection is most of the per-frame cost).
  std::string shape_predictor = "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";
  int detect_every = 8;

  // Neutral frames: a frame is "overreacted" and dropped when its landmark-model residual (RMS over
  // landmarks 17-67 in units of the outer-eye-corner distance, see landmark_model.h) is above
  // max(neutral_threshold, neutral_relative * the lowest residual). The relative part keeps a face
  // that differs more from the mean face (a higher residual in every frame) usable; on the sample
  // clip neutral frames score 0.03-0.04 and talking ones 0.045-0.08.
  double neutral_threshold = 0.045;
  double neutral_relative = 1.3;

  // Tracking: at most `flow_frames` frames (reference included), chosen for the widest spread of
  // head poses, are tracked densely; grid points every `grid_step` px over the face mask. Only
  // frames within `max_flow_rotation_deg` of the reference's head pose and within a factor
  // `max_flow_scale` of its face size are candidates (beyond, the flow fails on most of the face).
  int flow_frames = 40;
  double max_flow_rotation_deg = 30.0;
  double max_flow_scale = 1.5;
  double grid_step = 2.0;
  double forehead = 0.4;          // see FaceMaskOptions
  double fb_threshold = 0.75;     // px, see DenseTrackOptions
  double flow_highpass = 0.035;   // see DenseTrackOptions::highpass_sigma (0 = off)
  double min_track_fraction = 0.6;  // a grid track seen in fewer of the tracked frames is left out
                                    // of the factorization...
  // ...and placed afterwards under its cameras when seen in at least min_late_fraction of them,
  // when those frames turn enough to fix its depth (smallest singular value of their stacked camera
  // rows at least late_depth_ratio times the largest), and when it fits them within half the
  // outlier limit below; else dropped. Why: with the flow on high-passed frames the sample clip
  // loses ~840 of 5,200 tracks to the 0.6 rule, mostly on the cheek that turns away, which left a
  // hole there. Taking them into the factorization instead (min_track_fraction 0.4) bends the
  // cameras: synthetic clip 1.72 -> 1.92 % e3D. Placed afterwards: 467 of them come back on the
  // sample clip (372 dropped), and the synthetic clip scores 1.77 %.
  double min_late_fraction = 0.4;
  double late_depth_ratio = 0.1;
  // Tracks whose RMS reprojection residual is above max(outlier_factor * median, 1 px) are dropped
  // and the factorization is run again (tracks that slid onto the background or the hair).
  double outlier_factor = 3.0;

  // Refusals: fewer usable (neutral) frames than this, or a head that turns less than this.
  int min_frames = 8;
  double min_rotation_deg = 4.0;

  // The output is scaled to centimetres by the landmark model's outer-eye-corner distance (8.9 cm)
  // so it can stand beside the other rigs; false keeps reference-frame pixels.
  bool scale_to_cm = true;
  // Leave the mouth between the inner lips open (the transfer can then open the jaw without
  // stretching a membrane); false fills it.
  bool mouth_opening = true;

  // When not empty: writes reference.png (landmarks and mask on the reference frame), flow.png
  // (the flow to the frame of largest head rotation) and mask.png into this folder.
  std::filesystem::path debug_dir;
  // Progress lines ("landmarks 120/669"), e.g. to stderr. May be empty.
  std::function<void(const std::string&)> progress;
};

struct FrameReport {
  int frame = 0;            // frame number in the video
  std::string status;       // "tracked" (in the factorization), "kept" (neutral, not tracked),
                            // "overreacted", "no face", "outlier" (tracked, then
                            // dropped for its landmark residual)
  double residual = -1;     // landmark-model residual (-1 when no face)
  double yaw_deg = 0, pitch_deg = 0, roll_deg = 0;  // head pose from the landmark fit
  double track_fraction = -1;  // tracked frames: share of the tracks that passed the check
  double landmark_rms_px = -1;  // tracked frames: landmark reprojection RMS in this frame
};

struct ReconstructReport {
  std::string video;
  int video_width = 0, video_height = 0;  // working size (pixels everywhere are at this size)
  double fps = 0;
  int frames_in_video = 0;
  int stride = 1;
  int frames_decoded = 0;     // frames that went through landmark detection
  int frames_no_face = 0;
  int frames_overreacted = 0;
  int frames_kept = 0;        // neutral frames
  int frames_tracked = 0;     // of which densely tracked (reference included)
  int reference_frame = -1;   // frame number of the reference
  double reference_residual = 0;
  double neutral_threshold = 0;
  int detections = 0;         // face-detector runs (the rest were box carry-overs)
  int grid_points = 0, tracks_dropped_visibility = 0, tracks_dropped_outlier = 0;
  int tracks_placed_late = 0;  // seen in too few frames for the factorization, placed afterwards
  int mouth_line_points = 0;   // vertices added along the inner lips (mouth_opening)
  int frames_dropped_outlier = 0;  // tracked frames dropped for their landmark residual
  double missing_fraction = 0;  // share of the W entries that were imputed
  int vertices = 0, triangles = 0;
  double reprojection_rms_px = 0;       // all tracks, visible entries
  double landmark_rms_px = 0;           // 68 landmark vertices vs dlib's landmarks, tracked frames
  double landmark_rms_inner_px = 0;     // the same without the jaw line (17-67)
  double max_rotation_deg = 0;          // widest head rotation from the reference among tracked frames
  double singular_ratio = 0;            // sigma3 / sigma2 of W
  bool depth_reflected = false;         // whether the reflection was flipped (nose in front)
  double nose_depth_cm = 0;             // nose tip in front of the mean eye landmark (output units)
  // The 68 landmark vertices against the landmark model's (ICT FaceKit's mean face), aligned by a
  // similarity: RMS distance over RMS spread. A plausibility figure (a real face is not the mean
  // face, but a flat or distorted reconstruction is far from it): ~0.1 is face-like, and the
  // same landmarks flattened to one depth score about 0.4.
  double landmarks_vs_mean_face = 0;
  double px_to_output = 1;              // output units per reference-frame pixel
  std::string units;                    // "cm" or "px"
  std::vector<std::pair<std::string, double>> seconds;      // wall-clock time per step, in order
  std::vector<std::pair<std::string, double>> cpu_seconds;  // process CPU time per step (all threads)
  double total_seconds = 0, total_cpu_seconds = 0;
  std::vector<FrameReport> frames;
};

struct Reconstruction {
  // The face: neutral mesh (#V x 3, +Y up, looking along +Z; vertex colours from the reference
  // frame), no blendshapes, the 68 landmarks as vertices (Landmarks with vertex = index).
  Rig rig;
  ReconstructReport report;
  // Per vertex: its position in the reference frame (#V x 2 pixels), for texturing or checks.
  MatrixX2f reference_pixels;
};

// The ranges of the options above; the message names the first option out of range (by its CLI
// name). reconstruct() checks them first.
Status validate_reconstruct_options(const ReconstructOptions& options);

// Runs the whole stage. Errors (each a sentence a user can act on): options out of range,
// unreadable or non-video file, no face found, too few usable frames, too little head motion for
// depth, a failed factorization. Writes nothing except into options.debug_dir.
Result<Reconstruction> reconstruct(const std::filesystem::path& video, const ReconstructOptions& options = {});

// The report as JSON text (pretty-printed).
std::string report_to_json(const ReconstructReport& report);

}  // namespace facexfer::sfm
