// facexfer transfer: every expression of a source rig onto a target face (DESIGN §4), as a GLB
// with named morph targets and the landmarks, with a per-shape quality report; optionally a
// source performance carried over as a glTF animation or an OBJ sequence.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <tuple>

#include "host/cli/cli.h"
#include "host/cli/find_landmarks.h"
#include "host/core/context.h"
#include "host/core/file_util.h"
#include "host/io/rig.h"
#include "host/mapping/mapping_io.h"
#include "host/transfer/arkit.h"
#include "host/transfer/gltf_animation.h"
#include "host/transfer/mouth_cut.h"
#include "host/transfer/quality.h"
#include "host/transfer/sequence.h"
#include "host/transfer/target_shapes.h"
#include "host/transfer/transfer_rig.h"

namespace facexfer::cli {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == ',') {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else if (c != ' ') {
      cur += c;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

// The source performance, as weights per frame over the transferred shapes.
struct Performance {
  std::vector<float> times;
  Eigen::MatrixXf weights;                 // #frames x #transferred shapes
  std::vector<MatrixX3f> source_frames;    // mesh frames only: positions, for the direct OBJ path
  std::string summary;
  std::vector<std::string> notes;  // what reading it read off or left out
};

// fps: --fps when given (mesh frames and rows without times default to 30 a second).
Result<Performance> load_performance(const fs::path& path, const Rig& source, const std::vector<size_t>& picked,
                                     std::optional<double> fps) {
  Performance p;
  std::vector<std::string> names;
  for (size_t k : picked) names.push_back(source.names[k]);
  if (fs::is_directory(path)) {
    FX_ASSIGN_OR_RETURN(p.source_frames, transfer::read_mesh_frames(path, source.neutral.num_vertices()));
    std::vector<MatrixX3f> deltas;
    for (size_t k : picked) deltas.push_back(source.deltas[k]);
    std::vector<double> residual;
    p.weights = transfer::solve_frame_weights(source.neutral.V, deltas, p.source_frames, &residual);
    for (size_t f = 0; f < p.source_frames.size(); ++f) p.times.push_back(static_cast<float>(f / fps.value_or(30.0)));
    double worst = 0;
    for (double r : residual) worst = std::max(worst, r);
    char buf[200];
    std::snprintf(buf, sizeof buf, "%zu mesh frames, weights by least squares (worst RMS fit error %.3g source units)",
                  p.source_frames.size(), worst);
    p.summary = buf;
    return p;
  }
  const std::string ext = io::lower_extension(path);
  const bool gltf = ext == ".glb" || ext == ".gltf";
  if (!gltf && ext != ".csv" && ext != ".txt" && ext != ".tsv")
    return error(path.string() +
                 ": --frames takes a CSV of weights, a glTF/GLB animation of morph weights or a folder of OBJ meshes");
  transfer::WeightFrames w;
  if (gltf) {
    FX_ASSIGN_OR_RETURN(w, transfer::read_gltf_weights(path));
  } else {
    FX_ASSIGN_OR_RETURN(w, transfer::read_weights_csv(path, fps));
  }
  p.notes = w.notes;
  FX_ASSIGN_OR_RETURN(p.weights, transfer::weights_for(w, names, path.string(), &p.notes));
  p.times = w.times;
  p.summary = std::to_string(w.times.size()) + (gltf ? " keys" : " frames") + " of " +
              std::to_string(w.names.size()) + " weights from " + path.filename().string();
  return p;
}

int run_transfer(const Args& args) {
  const Command& self = commands().at("transfer");
  if (!args.positional().empty()) return usage_error(self, "unexpected argument '" + args.positional()[0] + "'");
  const auto source_path = args.get("source"), target_path = args.get("target"), out = args.get("output");
  if (!source_path) return usage_error(self, "missing --source RIG");
  if (!target_path) return usage_error(self, "missing --target MESH");
  if (!out) return usage_error(self, "missing -o OUT.glb");
  const std::string ext = io::lower_extension(*out);
  if (ext != ".glb" && ext != ".gltf") return usage_error(self, "-o " + *out + ": the output must be .glb or .gltf");

  transfer::TransferOptions options;
  if (args.flag("smooth") && args.flag("no-smooth")) return usage_error(self, "--smooth and --no-smooth together");
  options.smooth = args.flag("smooth");
  if (args.flag("fit-lids") && args.flag("no-fit-lids")) return usage_error(self, "--fit-lids and --no-fit-lids together");
  options.fit_lids = !args.flag("no-fit-lids");
  options.fill_tears = !args.flag("no-fill-tears");
  options.rigid_parts = !args.flag("no-rigid-parts");
  options.lids_in_front = !args.flag("no-lids-in-front");
  options.mapping.weld_seams = !args.flag("no-weld-seams");
  auto disp = parse_mapping_choice(args);
  if (!disp.ok()) return usage_error(self, disp.status().message());
  options.mapping.displacement_map =
      disp->affine ? mapping::DisplacementMap::kAffine : mapping::DisplacementMap::kSimilarity;
  options.mapping.displacement_scale = disp->scale;
  options.mapping.carry = disp->carry;
  auto levels = args.get_int("smooth-levels", options.smoothing.levels);
  auto iterations = args.get_int("smooth-iterations", options.smoothing.iterations);
  auto sigma = args.get_double("smooth-sigma", options.smoothing.sigma);
  auto lambda = args.get_double("smooth-lambda", options.smoothing.lambda);
  auto fps = args.get_double("fps", 30.0);
  for (const Status* s : {&levels.status(), &iterations.status(), &sigma.status(), &lambda.status(), &fps.status()})
    if (!s->ok()) return usage_error(self, s->message());
  options.smoothing.levels = static_cast<int>(*levels);
  options.smoothing.iterations = static_cast<int>(*iterations);
  options.smoothing.sigma = static_cast<float>(*sigma);
  options.smoothing.lambda = static_cast<float>(*lambda);
  if (Status s = ref::validate_tv_options(options.smoothing); !s.ok()) return usage_error(self, "--smooth-*: " + s.message());
  if (!(*fps > 0)) return usage_error(self, "--fps must be > 0");
  if (auto shapes = args.get("shapes")) {
    options.shapes = split_commas(*shapes);
    if (options.shapes.empty()) return usage_error(self, "--shapes names no shape");
  }
  if (args.get("sequence-obj") && !args.get("frames")) return usage_error(self, "--sequence-obj needs --frames");
  if (args.flag("cut-mouth") && args.get("mapping"))
    return usage_error(self, "--cut-mouth with --mapping: a saved mapping is of the mesh before the cut");
  if (args.flag("keep-scene") && args.flag("no-keep-scene")) return usage_error(self, "--keep-scene and --no-keep-scene together");

  // Inputs.
  io::LoadRigOptions sl, tl;
  sl.landmarks = args.get_or("source-landmarks", "");
  tl.landmarks = args.get_or("target-landmarks", "");
  if (auto m = args.get("source-meshes")) sl.meshes = split_names(*m);
  if (auto m = args.get("target-meshes")) tl.meshes = split_names(*m);
  if (Status s = check_outputs(args, {"output", "report"}, {"sequence-obj"}); !s.ok()) return fail("transfer", s);
  const auto t_command = std::chrono::steady_clock::now();
  std::cerr << "[transfer] loading source " << *source_path << "\n";
  auto source = io::load_rig(*source_path, sl);
  if (!source.ok()) return fail("transfer", source.status().with_context("--source " + *source_path));
  if (Status s = require_triangles(source->neutral, "--source " + *source_path); !s.ok()) return fail("transfer", s);
  if (source->num_shapes() == 0)
    return fail("transfer", error("--source " + *source_path + ": the rig has no blendshapes to transfer"));
  // Checked before the target is read and its landmarks found (seconds): a misspelt shape fails at once.
  auto picked = transfer::select_shapes(*source, options.shapes);
  if (!picked.ok()) return fail("transfer", picked.status().with_context("--shapes"));
  std::cerr << "[transfer] loading target " << *target_path << "\n";
  std::vector<std::string> target_notes;  // what of the target's materials was left out
  tl.notes = &target_notes;
  io::GltfOrigin origin;  // a glTF target's, for writing its file back whole
  tl.gltf_origin = &origin;
  auto target = io::load_rig(*target_path, tl);
  if (!target.ok()) return fail("transfer", target.status().with_context("--target " + *target_path));
  if (Status s = require_triangles(target->neutral, "--target " + *target_path); !s.ok()) return fail("transfer", s);
  // A glTF target with a skin, or with meshes left out of the transfer (a body beside the head),
  // is written back whole: the character keeps its skeleton, skin and the rest of itself.
  const bool gltf_target = !origin.blocks.empty();
  if (args.flag("keep-scene") && !gltf_target)
    return fail("transfer", error("--keep-scene: --target " + *target_path + " is not a glTF file (.glb, .gltf)"));
  const bool keep_scene = args.flag("keep-scene") || (!args.flag("no-keep-scene") && gltf_target &&
                                                      (origin.skins > 0 || origin.left_out > 0));
  for (const std::string& n : target_notes) std::cerr << "[transfer] note: " << n << "\n";
  if (Status s = apply_texture_option(args, target->neutral, "--target " + *target_path); !s.ok())
    return fail("transfer", s);
  if (std::string mat = describe_materials(target->neutral); !mat.empty())
    std::cerr << "[transfer] the output keeps the target's " << mat << "\n";
  const double load_ms = 1000 * seconds_since(t_command);
  // A face without landmarks gets them found as `facexfer landmarks` finds them, unless
  // --no-find-landmarks. Said here, where the file and the options are known.
  for (auto [what, path, rig] : {std::tuple{"source", *source_path, &*source}, std::tuple{"target", *target_path, &*target}}) {
    if (args.get("mapping") || !rig->landmarks.empty()) continue;
    const bool is_target = std::string(what) == "target";
    const FindLandmarksOptions fo{args.get_or("device", ""), is_target ? tl.meshes : sl.meshes,
                                  is_target ? args.get_or("texture", "") : ""};
    auto found = landmarks_of_face_without("transfer", what, path, rig->neutral, args.flag("no-find-landmarks"), fo);
    if (!found.ok()) return fail("transfer", found.status());
    rig->landmarks = std::move(*found);
  }
  std::vector<int32_t> cut_copies;  // the cut's vertices, each copying this one (a kept scene takes them)
  if (args.flag("cut-mouth")) {
    auto cut = transfer::cut_mouth(target->neutral, target->landmarks);
    if (!cut.ok()) return fail("transfer", cut.status().with_context("--cut-mouth, --target " + *target_path));
    if (cut->already_open) {
      std::cerr << "[transfer] --cut-mouth: the lips of " << *target_path << " are apart already; nothing cut\n";
    } else {
      std::cerr << "[transfer] cut the mouth open along the inner lips: " << cut->copied_from.size()
                << " vertices copied for the lower lip (the output has " << cut->mesh.num_vertices() << " vertices, "
                << target->neutral.num_vertices() << " before)"
                << (cut->lower_side.size() > cut->copied_from.size()
                        ? "; " + std::to_string(cut->lower_side.size() - cut->copied_from.size()) +
                              " lower-lip vertices of the mesh's pieces part from the upper lip as they are"
                        : std::string())
                << (cut->uncut.empty() ? std::string() : "; " + std::to_string(cut->uncut.size()) + " left whole on a hole's edge")
                << "\n";
      // The cut's two sides sit at one place: not seam copies to weld.
      options.mapping.weld_apart = cut->lower_side;
      // The target's own morphs move the copies as the vertices they copy.
      for (MatrixX3f& d : target->deltas) d = transfer::with_copies(d, cut->copied_from);
      target->neutral = std::move(cut->mesh);
      target->landmarks = std::move(cut->landmarks);
      cut_copies = std::move(cut->copied_from);
    }
  } else if (!args.get("mapping") && !target->landmarks.empty() &&
             !transfer::lips_parted(target->neutral, target->landmarks)) {
    std::cerr << "[transfer] the lips of " << *target_path << " are one surface: shapes that open the jaw stretch "
              << "it; --cut-mouth cuts the mouth open first\n";
  }
  // The target's own morphs go to the output beside the transferred ones (unless
  // --drop-target-morphs); the transfer itself does not read them.
  std::vector<std::string> own_names;
  std::vector<MatrixX3f> own_deltas;
  if (!args.flag("drop-target-morphs")) {
    own_names = std::move(target->names);
    own_deltas = std::move(target->deltas);
  }
  target->names.clear();
  target->deltas.clear();

  std::optional<Mapping> given;
  if (auto mp = args.get("mapping")) {
    auto m = mapping::read_mapping(*mp);
    if (!m.ok()) return fail("transfer", m.status().with_context("--mapping"));
    if (Status s = mapping::check_mapping_matches(*m, source->neutral, target->neutral); !s.ok())
      return fail("transfer", s.with_context("--mapping " + *mp + " does not fit these meshes"));
    given = std::move(m).value();
  }
  std::optional<Performance> perf;
  if (auto frames = args.get("frames")) {
    auto p = load_performance(*frames, *source, *picked,
                              args.get("fps") ? std::optional<double>(*fps) : std::nullopt);
    if (!p.ok()) return fail("transfer", p.status().with_context("--frames"));
    perf = std::move(p).value();
    std::cerr << "[transfer] performance: " << perf->summary << "\n";
    for (const std::string& n : perf->notes) std::cerr << "[transfer] performance: " << n << "\n";
  }

  auto ctx = open_device(args);
  if (!ctx.ok()) return fail("transfer", ctx.status());
  const vk::Device* device = *ctx ? (*ctx)->device.get() : nullptr;
  auto progress = [](const std::string& stage, size_t done, size_t total) {
    if (done == total || done == 0) std::cerr << "[transfer] " << stage << " " << done << "/" << total << "\n";
  };
  auto r = transfer::transfer_rig(*source, *target, options, device, given ? &*given : nullptr, progress);
  if (!r.ok()) return fail("transfer", r.status());

  // Outputs. With --arkit-names the GLB's morph targets take ARKit's names (and its sums of
  // halves, after the rig's own shapes, weight 0 in an animation: the halves carry it); the
  // report, the OBJ sequence and the printed table keep the source's names.
  const auto t_write = std::chrono::steady_clock::now();
  const Rig* written_rig = &r->rig;
  Rig arkit_rig;
  Eigen::MatrixXf arkit_weights;
  std::optional<transfer::ArkitNames> arkit;
  if (args.flag("arkit-names")) {
    arkit = transfer::arkit_names(r->rig.names);
    arkit_rig = r->rig;
    transfer::apply_arkit_names(*arkit, arkit_rig);
    written_rig = &arkit_rig;
    if (perf) {
      arkit_weights = Eigen::MatrixXf::Zero(perf->weights.rows(), Eigen::Index(arkit_rig.num_shapes()));
      arkit_weights.leftCols(perf->weights.cols()) = perf->weights;
    }
  }
  // The target's own morph targets first, in its order (a kept scene's animations of them stay
  // right), one the transfer also made (by name) taking the transferred shape.
  Rig with_own;
  transfer::TargetShapes own_info;
  const Eigen::MatrixXf* written_weights = perf ? (arkit ? &arkit_weights : &perf->weights) : nullptr;
  Eigen::MatrixXf own_weights;
  if (!own_names.empty()) {
    auto merged = transfer::with_target_shapes(*written_rig, own_names, own_deltas, &own_info);
    if (!merged.ok()) return fail("transfer", merged.status().with_context("--target " + *target_path));
    with_own = std::move(merged).value();
    written_rig = &with_own;
    if (perf) {
      own_weights = Eigen::MatrixXf::Zero(written_weights->rows(), Eigen::Index(with_own.num_shapes()));
      for (size_t k = 0; k < own_info.from_transfer.size(); ++k)
        if (own_info.from_transfer[k] >= 0) own_weights.col(Eigen::Index(k)) = written_weights->col(own_info.from_transfer[k]);
      written_weights = &own_weights;
    }
  }
  io::GltfSceneStats scene_stats;
  Status written = ok_status();
  if (keep_scene) {
    std::optional<io::GltfMorphAnimation> anim;
    if (perf) anim = io::GltfMorphAnimation{"performance", perf->times, *written_weights};
    written = io::write_gltf_scene(*target_path, origin, *written_rig, *out, {}, &scene_stats, anim ? &*anim : nullptr,
                                   cut_copies, args.get("texture") ? &target->neutral : nullptr);
  } else {
    written = perf ? transfer::write_gltf_animation(*written_rig, perf->times, *written_weights, *out)
                   : io::save_rig(*written_rig, *out);
  }
  const double write_ms = 1000 * seconds_since(t_write);
  if (!written.ok()) return fail("transfer", written.with_context("-o"));
  if (arkit) std::cerr << "[transfer] ARKit names: " << transfer::describe(*arkit) << "\n";
  if (own_info.kept > 0) {
    const std::string replaced = transfer::join_names(own_info.replaced);
    std::cerr << "[transfer] kept the target's own morph targets (" << own_info.kept << "), before the "
              << written_rig->num_shapes() - own_info.kept << (written_rig->num_shapes() - own_info.kept == 1 ? " new one" : " new ones")
              << (replaced.empty() ? std::string() : "; replaced by the transferred shape of that name or spelling: " + replaced)
              << " (--drop-target-morphs: the transferred shapes alone)\n";
  }
  if (keep_scene)
    std::cerr << "[transfer] kept the scene of " << *target_path << ": " << scene_stats.meshes << " mesh"
              << (scene_stats.meshes == 1 ? "" : "es") << " given the morph targets; nodes, skins ("
              << origin.skins << "), materials, animations and the other meshes as they were"
              << (scene_stats.dropped_channels > 0
                      ? "; " + std::to_string(scene_stats.dropped_channels) + " animation channel" +
                            (scene_stats.dropped_channels == 1 ? "" : "s") + " of the old morph weights dropped"
                      : std::string())
              << (scene_stats.padded_channels > 0
                      ? "; " + std::to_string(scene_stats.padded_channels) + " animation channel" +
                            (scene_stats.padded_channels == 1 ? "" : "s") +
                            " of its own morph weights kept (the new targets at weight 0)"
                      : std::string())
              << " (--no-keep-scene: the face alone)\n";
  std::cerr << "[transfer] wrote " << *out << " (" << written_rig->num_shapes() << (written_rig->num_shapes() == 1 ? " morph target" : " morph targets")
            << (r->rig.landmarks.empty() || (keep_scene && !scene_stats.landmarks) ? "" : ", 68 landmarks") << (perf ? ", 1 animation" : "") << ")\n";
  if (auto dir = args.get("sequence-obj")) {
    std::vector<MatrixX3f> frame_deltas;
    if (!perf->source_frames.empty()) {
      // Mesh frames: each frame's displacement goes through the mapping itself (on-line transfer).
      std::vector<MatrixX3f> fields;
      for (const auto& f : perf->source_frames) fields.push_back(f - source->neutral.V);
      transfer::TransferOptions frame_options = options;
      frame_options.lid_fit = r->lid_fit;  // the rig's lid fit: frames close the lids as its shapes do
      frame_options.rigid = r->rigid;      // and its rigid parts
      frame_options.source_eyes = r->source_eyes;  // and its eyes
      frame_options.target_eyes = r->target_eyes;
      auto fr = transfer::transfer_fields(source->neutral, source->landmarks, r->rig.neutral, r->mapping, fields,
                                          frame_options, device);
      if (!fr.ok()) return fail("transfer", fr.status().with_context("--frames"));
      frame_deltas = std::move(fr->fields);
    } else {
      for (Eigen::Index f = 0; f < perf->weights.rows(); ++f) {
        MatrixX3f d = MatrixX3f::Zero(r->rig.neutral.num_vertices(), 3);
        for (size_t k = 0; k < r->rig.num_shapes(); ++k) d += perf->weights(f, k) * r->rig.deltas[k];
        frame_deltas.push_back(std::move(d));
      }
    }
    if (Status s = transfer::write_obj_sequence(r->rig.neutral, frame_deltas, *dir); !s.ok())
      return fail("transfer", s.with_context("--sequence-obj"));
    std::cerr << "[transfer] wrote " << frame_deltas.size() << " OBJ frames to " << *dir << "\n";
  }
  if (auto report = args.get("report")) {
    if (Status s = io::write_file_atomically(*report, transfer::quality_json(r->quality)); !s.ok())
      return fail("transfer", s.with_context("--report"));
    std::cerr << "[transfer] wrote the quality report " << *report << "\n";
  }
  if (options.fit_lids) {
    // What the lid fit did per lid pair: the closing shape's scale (other shapes take it in
    // proportion to how far they close the lid), the move, and the closing shape's gap as carried
    // and as fitted (target units), so a user sees a lid it could not close.
    const transfer::LidFit& f = r->lid_fit;
    std::string line = "[transfer] lid fit:";
    for (int i = 0; i < 4; ++i) {
      if (f.fitted_gap[size_t(i)] < 0) {
        line += std::string(i ? ";" : "") + " " + transfer::kGapPairs[i].name + " left alone";
        continue;
      }
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s %s: closing shape x%.2f, move %.3g, gap %.3g -> %.3g (source closed %.3g)", i ? ";" : "",
                    transfer::kGapPairs[i].name, f.ratio[size_t(i)], double(f.move[size_t(i)].norm()),
                    f.carried_gap[size_t(i)], f.fitted_gap[size_t(i)], f.source_closed[size_t(i)]);
      line += buf;
    }
    std::cerr << line << "\n";
  }
  if (r->lid_vertices_moved > 0)
    // Which shapes had a lid brought back in front of an eyeball, so a user can look at them.
    std::cerr << "[transfer] lids in front of the eyes: " << r->lid_vertices_moved << " lid vertex moves in "
              << r->lid_shapes_moved << " shape" << (r->lid_shapes_moved == 1 ? "" : "s")
              << " that took a lid behind an eyeball deeper than the source's (--no-lids-in-front: as carried)\n";
  if (r->mapping_built && r->mapping_report.target_seam_copies > 0)
    // A mesh in pieces (its seams' vertices copied per piece): said, so that a user who counts
    // vertices knows why the copies move alike.
    std::cerr << "[transfer] seams: " << r->mapping_report.target_seam_copies << " of the target's "
              << r->rig.neutral.num_vertices() << " vertices are copies at the place of another (the pieces of "
              << "its UV seams, hard edges or materials), welded: each moves with its vertex "
                 "(--no-weld-seams: on its own)\n";
  // Likewise the source's copies that every shape moves alike (a rig exported in pieces); a
  // handful is usual (ICT FaceKit: 208 around the eyes), so only a rig in pieces is told.
  if (r->mapping_built && r->mapping_report.source_seam_copies > source->neutral.num_vertices() / 100)
    std::cerr << "[transfer] source seams: " << r->mapping_report.source_seam_copies << " of the source's "
              << source->neutral.num_vertices() << " vertices are copies at the place of another that every shape "
              << "moves alike, welded for the mapping (--no-weld-seams: each piece on its own)\n";
  if (!r->rigid.empty()) {
    // Which separate parts moved as rigid bodies, so a user who wanted them to bend knows.
    size_t vertices = 0, anchors = 0;
    for (const auto& p : r->rigid.parts) {
      vertices += p.vertices.size();
      anchors += p.anchors.size();
    }
    std::cerr << "[transfer] rigid parts: " << r->rigid.parts.size() << " separate part"
              << (r->rigid.parts.size() == 1 ? "" : "s") << " (" << vertices
              << " vertices) moved as rigid bodies, fitted to the " << anchors
              << " vertices that landed on source parts moving as one (--no-rigid-parts: vertex by vertex)\n";
  }
  std::cerr << transfer::quality_table(r->quality);
  if (!r->quality.empty()) {
    std::string one_lip;
    for (const transfer::GapQuality& g : r->quality.front().gaps)
      if (g.unmeasurable == transfer::kOnOneLip)
        one_lip += (one_lip.empty() ? "" : ", ") + std::to_string(g.upper) + "/" + std::to_string(g.lower);
    if (!one_lip.empty())
      std::cerr << "[transfer] the lip landmarks " << one_lip << " of " << *target_path
                << " lie on one lip (the mesh parts the lips beside them), so their gaps are not measured (lip gap "
                   "\"-\"); to measure them, put 61-63 on the upper lip and 65-67 on the lower "
                   "(facexfer landmarks, then --target-landmarks)\n";
  }
  size_t flagged = 0;
  for (const auto& q : r->quality) flagged += !q.warnings.empty();
  const auto& t = r->timings;
  std::fprintf(stderr,
               "[transfer] %zu shapes on %s, %zu flagged for a look; ms: mapping %.1f%s, transfer %.1f, smoothing "
               "%.1f, report %.1f, total %.1f; reading the inputs %.1f, writing %s %.1f; the command %.1f\n",
               r->rig.num_shapes(), r->device.c_str(), flagged, t.mapping_ms, r->mapping_built ? "" : " (given)",
               t.transfer_ms, t.smooth_ms, t.quality_ms, t.total_ms, load_ms, out->c_str(), write_ms,
               1000 * seconds_since(t_command));
  return kExitOk;
}

const Register reg(
    {"transfer", "transfer every expression of a source rig onto a target face",
     std::string("usage: facexfer transfer --source RIG --target MESH -o OUT.glb [options]\n\n"
                 "Carries every blendshape of RIG (or those named by --shapes) onto MESH through the mapping\n"
                 "(built here, or read with --mapping), optionally smooths the displacements (--smooth:\n"
                 "Gaussian-weighted TV, landmarks fixed) and writes OUT.glb: MESH with its UVs, colours,\n"
                 "polygons and materials (an OBJ's MTL or a glTF's, PNG/JPEG textures embedded), one named\n"
                 "morph target per shape, and the 68 landmarks. RIG: an ICT FaceKit or Jeeliz folder, a folder of\n"
                 "OBJs, or a .glb with morph targets; MESH: an OBJ, a rig folder or a .glb (its own morphs are\n"
                 "kept, first, unless --drop-target-morphs). Both need 68 landmarks (a sidecar, the folder's own, or the options);\n"
                 "a face without them gets them found as `facexfer landmarks` finds them (human faces\n"
                 "seen from the front; --no-find-landmarks: an error instead).\n"
                 "Prints a quality report per shape (flipped triangles, largest displacement against the\n"
                 "source's, lid and lip gaps, lips or lids passing through each other); a shape to look\n"
                 "at says LOOK and why. Flips of triangles under a tenth of the median one, and a shape\n"
                 "that moves only what the target has no counterpart for, are notes; a lip gap between\n"
                 "landmarks that lie on one lip (or one triangle) is not measured (\"-\").\n\n"
                 "options:\n"
                 "  -o, --output OUT.glb       the rig to write (.glb or .gltf)\n"
                 "  --mapping FILE             reuse a mapping written by `facexfer map` (checked against both meshes)\n"
                 "  --shapes a,b,c             transfer only these shapes (ARKit's spellings match the rig's:\n"
                 "                             eyeBlinkLeft is eyeBlink_L; browInnerUp takes both halves)\n"
                 "  --arkit-names              name the morph targets as ARKit does (eyeBlink_L: eyeBlinkLeft),\n"
                 "                             adding ARKit's browInnerUp and cheekPuff as the sums of a rig's\n"
                 "                             left and right halves; shapes ARKit lacks keep their names\n"
                 "  --source-landmarks FILE    landmark JSON for RIG;  --target-landmarks FILE  for MESH\n"
                 "  --source-meshes a,b        of a .glb/.gltf RIG, read only these meshes (node or mesh names;\n"
                 "                             default: every mesh of its scene);  --target-meshes a,b  for MESH\n"
                 "  --no-find-landmarks        fail on a face without landmarks instead of finding them\n") + kTextureHelp + std::string(
                 "  --report FILE.json         write the quality report as JSON\n"
                 "  --smooth                   smooth the transferred displacements (off by default: with one\n"
                 "                             rotation and scale for the whole face the field has no seams to\n"
                 "                             hide, and on the ground truth the smoothing only added error)\n"
                 "  --no-smooth                no smoothing (the default)\n"
                 "  --fit-lids                 fit the motion around each eye so that a lid the source\n"
                 "                             closes closes on the target too (the default)\n"
                 "  --no-fit-lids              carry the lids' motion as it is (a wider eye than the\n"
                 "                             source's then stays open after a blink)\n"
                 "  --no-fill-tears            keep the displacements where the mapping tears (neighbours\n"
                 "                             landing far apart on the source, away from the lids and\n"
                 "                             lips); by default they are filled in from the vertices\n"
                 "                             around\n"
                 "  --no-lids-in-front         leave a lid that a shape takes behind an eyeball there; by\n"
                 "                             default, where it goes deeper behind the target's eyeball\n"
                 "                             than the source's lid behind the source's, it moves out\n"
                 "                             in front of it\n"
                 "  --no-rigid-parts           bend separate parts (teeth, eyeballs) vertex by vertex; by\n"
                 "                             default a part that lands mostly on source parts moving as\n"
                 "                             one rigid body (ICT FaceKit's upper or lower teeth) moves\n"
                 "                             rigidly with them\n"
                 "  --no-weld-seams            move each copy of a seam's vertices (a glTF's pieces along its\n"
                 "                             UV seams, hard edges and materials) on its own; by default the\n"
                 "                             copies at one place are one vertex to the mapping, tear fill,\n"
                 "                             smoothing and lid fit, and move alike (the mesh stays closed)\n"
                 "  --keep-scene               write a glTF target back whole: its file as it was (nodes,\n"
                 "                             skins, materials, animations, other meshes) with the morph\n"
                 "                             targets on the meshes transferred (and, when one mesh was\n"
                 "                             read, its landmarks in that mesh's extras, which a later run\n"
                 "                             with --target-meshes that mesh reads; a --frames performance\n"
                 "                             is its animation of those meshes' weights); the default for a\n"
                 "                             target with a skin or with meshes left out by --target-meshes\n"
                 "  --no-keep-scene            write the face alone (the transferred meshes as one)\n"
                 "  --drop-target-morphs       leave out MESH's own morph targets; by default they are kept,\n"
                 "                             in their order before the transferred ones (a kept scene's\n"
                 "                             animations of them stay), one of a transferred shape's name\n"
                 "                             or spelling (eyeBlinkLeft: eyeBlink_L) taking that shape under\n"
                 "                             its own name (with --cut-mouth the copies move as the\n"
                 "                             vertices they copy)\n"
                 "  --cut-mouth                cut a closed mouth open along the inner lips first, so that\n"
                 "                             the lips part as the source's do (for a scan or sculpt whose\n"
                 "                             lips are one surface: without it an opening jaw stretches it);\n"
                 "                             the lower lip's vertices along the cut are copied, appended\n"
                 "                             after the mesh's own (same places: the neutral looks the same;\n"
                 "                             in a kept scene, into the mesh that holds the lips, with their\n"
                 "                             skin weights and UVs copied too)\n") + kMappingChoiceHelp + std::string(
                 "                             (these three are ignored with --mapping: the file holds its maps)\n"
                 "  --smooth-levels L          neighbour rings (default 2)\n"
                 "  --smooth-sigma S           Gaussian width over rings (default 1)\n"
                 "  --smooth-lambda X          strength, relative to each shape's largest displacement (default 0.002)\n"
                 "  --smooth-iterations N      iterations (default 20)\n"
                 "  --frames FILE|DIR          a source performance: a CSV of weights (header of shape names,\n"
                 "                             ARKit-style names match ICT's: eyeBlinkLeft = eyeBlink_L; optional\n"
                 "                             first column time [s], frame or Timecode: Live Link Face's CSV\n"
                 "                             reads as it is; an ARKit shape the rig has as two halves, such as\n"
                 "                             browInnerUp, drives both; one it lacks, such as tongueOut, is left\n"
                 "                             out with a note; any other unknown name is an error), a .glb/.gltf\n"
                 "                             with an animation of\n"
                 "                             morph weights (its mesh's extras.targetNames name them, as Blender\n"
                 "                             and facexfer write them; one frame per key), or a folder of OBJ\n"
                 "                             meshes of RIG's topology (weights fitted by least squares); OUT.glb\n"
                 "                             then carries it as an animation of the morph weights\n"
                 "  --fps F                    frame rate of --frames without times (default 30), or of a\n"
                 "                             Live Link Face CSV's Timecode (default: read off it)\n"
                 "  --sequence-obj DIR         also write the target's performance as OBJ frames (mesh frames are\n"
                 "                             transferred frame by frame, CSV frames mixed from the morphs)\n") +
         kDeviceHelp,
     {"cpu", "smooth", "no-smooth", "fit-lids", "no-fit-lids", "no-fill-tears", "no-rigid-parts", "no-lids-in-front", "no-find-landmarks",
      "cut-mouth", "arkit-names", "no-weld-seams", "keep-scene", "no-keep-scene", "drop-target-morphs"},
     {"source", "target", "output", "mapping", "shapes", "source-landmarks", "target-landmarks", "source-meshes",
      "target-meshes", "report", "texture",
      "smooth-levels", "smooth-sigma", "smooth-lambda", "smooth-iterations", "frames", "fps", "sequence-obj", "device",
      "carry", "displacement-map", "displacement-scale"},
     run_transfer});

}  // namespace
}  // namespace facexfer::cli
