// facexfer landmarks: automatic 68 landmarks for a mesh that has none (issue 3, item 6). Renders
// the mesh frontally offscreen, finds the face and its 68 points with dlib, and lifts each point
// onto the surface through the render's triangle-id / barycentric targets.
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cpu_reference/project.h"
#include "host/cli/cli.h"
#include "host/core/context.h"
#include "host/core/file_util.h"
#include "host/io/landmarks_json.h"
#include "host/io/obj.h"
#include "host/io/rig.h"
#include "host/render/camera.h"
#include "host/render/image_io.h"
#include "host/render/lift.h"
#include "host/render/renderer.h"
#include "host/cli/sfm_module.h"
#include "host/sfm/face_detector.h"

namespace facexfer::cli {
namespace {

constexpr const char* kName = "landmarks";

using Clock = std::chrono::steady_clock;
double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// The landmark groups of the 68-point convention, for the --compare report.
struct Group {
  const char* name;
  int first, last;  // inclusive
};
constexpr Group kGroups[] = {{"jaw", 0, 16}, {"brows", 17, 26}, {"nose", 27, 35}, {"eyes", 36, 47}, {"lips", 48, 67}};

// The views tried in turn when neither --front nor --up is given, until dlib finds a face. dlib's
// detector finds upright faces seen from the front, so each is a direction the face looks and an
// up: first the default (a face looking along +Z, Y up: ICT FaceKit, most scans and OBJ exports),
// then the same turned round, then Z up (Blender's convention: a face looking along -Y), then the
// sides. Upside-down and lying faces are left to --front/--up.
struct View {
  Eigen::Vector3f front, up;
};
const View kViews[] = {{{0, 0, 1}, {0, 1, 0}},  {{0, 0, -1}, {0, 1, 0}}, {{0, -1, 0}, {0, 0, 1}},
                       {{0, 1, 0}, {0, 0, 1}},  {{1, 0, 0}, {0, 1, 0}},  {{-1, 0, 0}, {0, 1, 0}},
                       {{1, 0, 0}, {0, 0, 1}},  {{-1, 0, 0}, {0, 0, 1}}};

std::string vec3_text(const Eigen::Vector3f& v) {
  std::ostringstream s;
  s << v.x() << "," << v.y() << "," << v.z();
  return s.str();
}

// A hand annotation (--points): {"size": N, "points": [[x, y] x 68]}, pixel coordinates of the
// front render at --size N (x = column, y = row, as `facexfer render --views front --size N` and
// --debug-png show it). Taken in place of dlib's detection, with the points' bounding box as the
// face box. For faces dlib does not know (an animal, a stylised character).
Result<sfm::DetectedFace> read_points(const std::filesystem::path& path, int64_t size) {
  FX_ASSIGN_OR_RETURN(const std::string text, io::read_file(path));
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  const std::string where = path.string() + ": ";
  if (j.is_discarded() || !j.is_object()) return error(where + "not a JSON object");
  if (!j.contains("size") || !j["size"].is_number_integer())
    return error(where + "needs \"size\", the render size in pixels the points were placed on");
  if (j["size"].get<int64_t>() != size)
    return error(where + "the points were placed on a " + std::to_string(j["size"].get<int64_t>()) +
                 " px render; give --size " + std::to_string(j["size"].get<int64_t>()));
  if (!j.contains("points") || !j["points"].is_array() || j["points"].size() != kNumLandmarks)
    return error(where + "needs \"points\": 68 [x, y] pairs (iBUG order)");
  sfm::DetectedFace face;
  face.box = {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
              -std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity()};
  for (int i = 0; i < kNumLandmarks; ++i) {
    const nlohmann::json& p = j["points"][size_t(i)];
    if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number())
      return error(where + "point " + std::to_string(i) + " is not an [x, y] pair of numbers");
    const float x = p[0].get<float>(), y = p[1].get<float>();
    if (!(x >= 0 && y >= 0 && x < float(size) && y < float(size)))
      return error(where + "point " + std::to_string(i) + " lies outside the " + std::to_string(size) + " px render");
    face.landmarks[size_t(i)] = {x, y};
    face.box.x0 = std::min(face.box.x0, x);
    face.box.y0 = std::min(face.box.y0, y);
    face.box.x1 = std::max(face.box.x1, x + 1);
    face.box.y1 = std::max(face.box.y1, y + 1);
  }
  return face;
}

// Prints the 3D error per group, split into its part in the image plane (what dlib decided) and
// along the view axis (where the lifted pixel met the surface).
void print_comparison(const Mesh& mesh, const render::Camera& cam, const Landmarks& found, const Landmarks& truth,
                      double mm_per_unit) {
  const MatrixX3f a = landmark_positions(mesh, found), b = landmark_positions(mesh, truth);
  std::vector<double> err(kNumLandmarks), plane(kNumLandmarks), depth(kNumLandmarks);
  for (int i = 0; i < kNumLandmarks; ++i) {
    const Eigen::Vector3f d = cam.camera_from_world.linear() * Eigen::Vector3f(a.row(i) - b.row(i));
    err[i] = d.cast<double>().norm() * mm_per_unit;
    plane[i] = d.head<2>().cast<double>().norm() * mm_per_unit;
    depth[i] = std::abs(d.z()) * mm_per_unit;
  }
  auto stats = [&](int first, int last, double* mean, double* max, double* mean_plane = nullptr,
                   double* mean_depth = nullptr) {
    double s = 0, m = 0, sp = 0, sd = 0;
    for (int i = first; i <= last; ++i) {
      s += err[i];
      sp += plane[i];
      sd += depth[i];
      m = std::max(m, err[i]);
    }
    *mean = s / (last - first + 1);
    *max = m;
    if (mean_plane) *mean_plane = sp / (last - first + 1);
    if (mean_depth) *mean_depth = sd / (last - first + 1);
  };
  std::cerr << "landmarks: error against the given landmarks (mm, at " << mm_per_unit << " mm per mesh unit):\n";
  std::cerr << std::fixed << std::setprecision(2);
  for (const Group& g : kGroups) {
    double mean, max, mp, md;
    stats(g.first, g.last, &mean, &max, &mp, &md);
    std::cerr << "  " << std::left << std::setw(8) << g.name << " mean " << std::setw(6) << mean << " max "
              << std::setw(6) << max << " (mean in the image plane " << std::setw(5) << mp << ", in depth " << md
              << ")\n";
  }
  if (std::getenv("FACEXFER_LANDMARKS_VERBOSE")) {
    for (int i = 0; i < kNumLandmarks; ++i)
      std::cerr << "  " << i << " " << io::landmark_region(i) << ": " << err[i] << " (plane " << plane[i]
                << ", depth " << depth[i] << "; found on triangle " << found.points[i].triangle << " of vertex "
                << (found.points[i].triangle >= 0 ? mesh.F(found.points[i].triangle, 0) : found.points[i].vertex)
                << ", truth vertex " << truth.points[i].vertex << ")\n";
  }
  double mean, max;
  stats(17, 67, &mean, &max);
  std::cerr << "  non-jaw  mean " << std::setw(6) << mean << " max " << max << "\n";
  stats(0, 67, &mean, &max);
  std::cerr << "  all      mean " << std::setw(6) << mean << " max " << max << "\n";
}

int run_landmarks(const Args& args) {
  const Command& self = commands().at(kName);
  if (args.positional().size() != 1)
    return usage_error(self, "expected one MESH, got " + std::to_string(args.positional().size()));
  auto output = args.get("output");
  if (!output) return usage_error(self, "missing -o MESH.landmarks.json");
  auto front = parse_vec3(args.get_or("front", "0,0,1"), "front");
  if (!front.ok()) return usage_error(self, front.status().message());
  auto up = parse_vec3(args.get_or("up", "0,1,0"), "up");
  if (!up.ok()) return usage_error(self, up.status().message());
  auto size = args.get_int("size", 1024);
  if (!size.ok() || *size < 64 || *size > 8192) return usage_error(self, "--size must be 64..8192");
  auto mm_per_unit = args.get_double("mm-per-unit", 10.0);
  if (!mm_per_unit.ok() || !(*mm_per_unit > 0)) return usage_error(self, "--mm-per-unit must be > 0");
  if (Status s = check_outputs(args, {"output"}); !s.ok()) return fail(kName, s);
  const std::filesystem::path mesh_path = args.positional()[0];

  const auto t0 = Clock::now();
  // An OBJ is read alone (a rig folder would also read every expression, which is not needed).
  io::LoadRigOptions load;
  if (auto m = args.get("meshes")) load.meshes = split_names(*m);
  Result<Mesh> mesh_or = io::lower_extension(mesh_path) == ".obj" && load.meshes.empty()
                             ? io::read_obj(mesh_path)
                             : [&]() -> Result<Mesh> {
                                 FX_ASSIGN_OR_RETURN(Rig rig, io::load_rig(mesh_path, load));
                                 return std::move(rig.neutral);
                               }();
  if (!mesh_or.ok()) return fail(kName, mesh_or.status());
  const Mesh& mesh = *mesh_or;
  if (mesh.num_faces() == 0) return fail(kName, error(mesh_path.string() + " has no faces to render"));
  auto texture_or = render_texture(args, mesh, kName);  // a scan's colour map helps dlib
  if (!texture_or.ok()) return fail(kName, texture_or.status());
  const std::optional<render::ImageRGBA8>& texture = *texture_or;
  std::optional<Landmarks> truth;
  if (auto c = args.get("compare")) {
    auto lm = io::read_landmarks_json(*c, mesh);
    if (!lm.ok()) return fail(kName, lm.status());
    truth = std::move(*lm);
  }
  const auto t_load = Clock::now();

  // Render the front view and find the face: dlib, or the points given by hand. Without --front
  // and --up, the other axis-aligned views follow the default until dlib finds a face (kViews).
  auto ctx = vk::Context::create(args.get_or("device", ""));
  if (!ctx.ok()) return fail(kName, ctx.status());
  auto renderer = render::Renderer::create(*ctx->device);
  if (!renderer.ok()) return fail(kName, renderer.status());
  const auto t_device = Clock::now();
  render::FramingOptions fo;
  fo.width = fo.height = static_cast<int>(*size);
  fo.projection = args.flag("perspective") ? render::Projection::kPerspective : render::Projection::kOrthographic;
  std::optional<sfm::DetectedFace> given;
  if (auto pf = args.get("points")) {
    auto g = read_points(*pf, *size);
    if (!g.ok()) return fail(kName, g.status());
    given = std::move(*g);
  }
  const bool search = !given && !args.get("front") && !args.get("up");
  std::vector<View> views = {{*front, *up}};
  if (search) views.assign(std::begin(kViews), std::end(kViews));
  std::optional<render::Camera> cam;
  std::optional<render::RenderImages> images;
  // Frames and renders the mesh as seen in `v` into cam and images.
  const auto render_view = [&](const View& v) -> Status {
    FX_ASSIGN_OR_RETURN(render::Camera c, render::frame_mesh(mesh.V, v.front, v.up, fo));
    cam = std::move(c);
    FX_ASSIGN_OR_RETURN(render::RenderImages im, renderer->render(mesh, *cam, {}, texture ? &*texture : nullptr));
    images = std::move(im);
    return ok_status();
  };
  // A view that cannot frame the mesh (--front parallel to --up) is the user's to fix.
  if (auto c = render::frame_mesh(mesh.V, views[0].front, views[0].up, fo); !c.ok())
    return usage_error(self, c.status().message());
  std::vector<sfm::DetectedFace> faces;
  double render_s = 0, detect_s = 0, module_s = 0;
  size_t view = 0;
  for (; view < views.size(); ++view) {
    const auto t_view = Clock::now();
    if (Status st = render_view(views[view]); !st.ok()) return fail(kName, st);
    auto t_found = Clock::now();
    render_s += seconds(t_view, t_found);
    if (given) {
      faces.push_back(*given);
      break;
    }
    auto sfm_api = cli::sfm_module();
    if (!sfm_api.ok()) return fail(kName, sfm_api.status());
    const auto t_model = Clock::now();
    module_s += seconds(t_found, t_model);
    sfm::ImageRGB8 rgb{images->width, images->height, render::rgb_bytes(*images)};
    auto found = (*sfm_api)->detect_faces(args.get_or("model", sfm::kDefaultShapePredictorPath),
                                          sfm::FaceDetectorOptions{}, rgb);
    if (!found.ok()) return fail(kName, found.status());
    detect_s += seconds(t_model, Clock::now());
    faces = std::move(*found);
    if (!faces.empty()) break;
  }
  if (view > 0 && view < views.size())
    std::cerr << "landmarks: no face in the default view (front 0,0,1, up 0,1,0); found one with --front "
              << vec3_text(views[view].front) << " --up " << vec3_text(views[view].up)
              << " (give them to skip the search)\n";
  view = std::min(view, views.size() - 1);
  const auto t_detect = Clock::now();

  const auto write_debug = [&](const std::vector<Eigen::Vector2f>& detected,
                               const std::vector<Eigen::Vector2f>& lifted) -> Status {
    auto path = args.get("debug-png");
    if (!path) return ok_status();
    render::ImageRGBA8 img = render::color_image(*images);
    for (size_t i = 3; i < img.pixels.size(); i += 4) img.pixels[i] = 255;
    const float radius = std::max(1.5f, static_cast<float>(*size) / 250.f);
    render::draw_points(img, lifted, radius, {0.1f, 0.9f, 0.2f});
    render::draw_points(img, detected, 0.5f * radius, {1.f, 0.1f, 0.1f});
    return render::write_png(img, *path);
  };

  if (faces.empty()) {
    if (views.size() > 1 && args.get("debug-png")) {  // the debug image shows the default view
      if (Status st = render_view(views[0]); !st.ok()) return fail(kName, st);
    }
    if (Status s = write_debug({}, {}); !s.ok()) return fail(kName, s);
    std::ostringstream msg;
    msg << "no face found in the frontal render of " << mesh_path.string() << " (" << *size << "x" << *size
        << " px, looking along -front with front " << args.get_or("front", "0,0,1") << ", up "
        << args.get_or("up", "0,1,0")
        << (search ? ", nor in the " + std::to_string(views.size() - 1) +
                         " other views with the face looking along an axis, up +Y or +Z"
                   : std::string())
        << "). dlib's detector finds human faces seen from the front; if the mesh faces another way, give "
           "--front/--up (check with `facexfer render`); an animal or strongly stylised face (e.g. the "
           "Jeeliz fox) has no dlib face: place its 68 points by hand on `facexfer render --views front "
           "--size N` and give them with --points (or write a landmarks JSON directly, format in "
           "host/io/landmarks_json.h)";
    return fail(kName, error(msg.str()));
  }
  if (faces.size() > 1) {
    std::cerr << "landmarks: " << faces.size() << " faces found in the render; using the largest\n";
  }
  const sfm::DetectedFace& face = faces.front();

  // Lift onto the skin only. Inner parts and small separate pieces (eyeballs, eyelashes, the
  // "eye occlusion" shells, teeth, tongue of ICT FaceKit) are seen through the eye and mouth
  // openings, but a landmark belongs on the lid or lip. Skin = every connected component that
  // covers at least 10 % of the mesh pixels inside the face box; the others are dropped and the
  // view rendered again, so a point over an opening falls on background and moves to the
  // nearest skin pixel (the lid or lip margin).
  int32_t num_components = 0;
  // Welded (mesh.h): a head exported in pieces along its UV seams (the Jeeliz boy: 655 pieces, 16
  // once welded) is one skin, not hundreds of pieces each measured against the 10 % bar.
  const std::vector<int32_t> component = welded_components(mesh, 1e-6, &num_components);
  std::vector<int64_t> pixels_of(num_components, 0);
  int64_t face_pixels = 0;
  for (int y = std::max(0, static_cast<int>(face.box.y0)); y < std::min(images->height, static_cast<int>(face.box.y1)); ++y)
    for (int x = std::max(0, static_cast<int>(face.box.x0)); x < std::min(images->width, static_cast<int>(face.box.x1)); ++x)
      if (const int32_t t = images->triangle_at(x, y); t >= 0) {
        ++pixels_of[component[mesh.F(t, 0)]];
        ++face_pixels;
      }
  std::vector<bool> skin(num_components);
  int skin_components = 0;
  for (int32_t c = 0; c < num_components; ++c) {
    skin[c] = pixels_of[c] >= std::max<int64_t>(1, face_pixels / 10);
    skin_components += skin[c];
  }
  std::optional<render::RenderImages> skin_images;
  std::vector<int32_t> skin_to_mesh;  // triangle of the skin-only mesh -> triangle of `mesh`
  Mesh skin_mesh_for_facing;
  if (skin_components < num_components) {
    Mesh& skin_mesh = skin_mesh_for_facing;
    skin_mesh.V = mesh.V;
    for (Eigen::Index t = 0; t < mesh.F.rows(); ++t)
      if (skin[component[mesh.F(t, 0)]]) skin_to_mesh.push_back(static_cast<int32_t>(t));
    skin_mesh.F.resize(static_cast<Eigen::Index>(skin_to_mesh.size()), 3);
    for (size_t i = 0; i < skin_to_mesh.size(); ++i) {
      skin_mesh.F.row(static_cast<Eigen::Index>(i)) = mesh.F.row(skin_to_mesh[i]);
      skin_mesh.face_polygon.push_back(static_cast<int32_t>(i));
      skin_mesh.polygon_sizes.push_back(3);
    }
    auto si = renderer->render(skin_mesh, *cam);
    if (!si.ok()) return fail(kName, si.status());
    skin_images = std::move(*si);
    std::cerr << "landmarks: lifting onto " << skin_components << " of " << num_components
              << " connected components (the skin; " << num_components - skin_components
              << " inner or small parts left out)\n";
  }
  render::RenderImages lift_images = skin_images ? std::move(*skin_images) : *images;
  {
    // A landmark belongs on the outside of the face. Where the view looks through an opening
    // into the inside of the head (the Jeeliz boy's lower lids, over separate eye pieces, were
    // lifted onto the back of the skull), the pixel shows a triangle facing away from the
    // camera: such pixels count as background, so the point moves to the nearest outside pixel.
    // Left alone when most of the face box faces away (a mesh wound the other way round).
    const Mesh& drawn = skin_images ? skin_mesh_for_facing : mesh;
    const Eigen::Matrix3f R = cam->camera_from_world.linear();
    int64_t covered = 0, away = 0;
    const MatrixX3f normals = ref::triangle_cross_normals(drawn.V, drawn.F);
    std::vector<char> faces_away(static_cast<size_t>(drawn.F.rows()));
    for (Eigen::Index t = 0; t < drawn.F.rows(); ++t)
      faces_away[static_cast<size_t>(t)] = (R * normals.row(t).transpose()).z() < 0;
    for (int y = std::max(0, static_cast<int>(face.box.y0)); y < std::min(lift_images.height, static_cast<int>(face.box.y1)); ++y)
      for (int x = std::max(0, static_cast<int>(face.box.x0)); x < std::min(lift_images.width, static_cast<int>(face.box.x1)); ++x)
        if (const int32_t t = lift_images.triangle_at(x, y); t >= 0) {
          ++covered;
          away += faces_away[static_cast<size_t>(t)];
        }
    if (away > 0 && 2 * away < covered) {
      for (size_t i = 0; i < lift_images.triangle.size(); ++i) {
        const int32_t t = lift_images.triangle[i];
        if (t < 0 || !faces_away[static_cast<size_t>(t)]) continue;
        lift_images.triangle[i] = -1;
        lift_images.depth[i] = std::numeric_limits<float>::infinity();
      }
    }
  }

  // Lift each 2D point onto the surface.
  const std::vector<Eigen::Vector2f> points(face.landmarks.begin(), face.landmarks.end());
  render::LiftOptions lift;
  lift.max_radius = std::max(4, static_cast<int>(*size) / 20);
  if (!args.flag("no-snap")) {
    // The front-surface snap (lift.h), scaled by the detected face: within 2.5 % of the face
    // box's width, a surface more than 10 % of the face's width nearer the camera wins (on ICT
    // FaceKit about 10 px and 15 mm: the lip margins in front of the inside of the head seen
    // through the mouth, the jaw in front of the neck; small enough steps such as the nostrils
    // under the nose tip are left alone).
    const float box_px = face.box.x1 - face.box.x0;
    const float centre_depth = [&] {
      const int cx = static_cast<int>(0.5f * (face.box.x0 + face.box.x1));
      const int cy = static_cast<int>(0.5f * (face.box.y0 + face.box.y1));
      const auto hit = lift_images.nearest_covered(cx, cy, lift.max_radius);
      return hit ? lift_images.depth[static_cast<size_t>(hit->y()) * lift_images.width + hit->x()] : cam->far_depth;
    }();
    const float world_per_px =
        cam->projection == render::Projection::kOrthographic
            ? cam->ortho_height / static_cast<float>(cam->height)
            : 2.f * centre_depth * std::tan(0.5f * cam->fov_y_degrees * 3.14159265f / 180.f) /
                  static_cast<float>(cam->height);
    lift.front_radius = std::max(2, static_cast<int>(std::lround(0.025f * box_px)));
    lift.front_tolerance = 0.10f * box_px * world_per_px;
  }
  auto lifted = render::lift_points(lift_images, points, lift);
  if (!lifted.ok()) return fail(kName, lifted.status().with_context("lifting the detected landmarks"));
  Landmarks result;
  std::vector<Eigen::Vector2f> reprojected;
  for (int i = 0; i < kNumLandmarks; ++i) {
    render::LiftedPoint& lp = (*lifted)[i];
    if (!skin_to_mesh.empty()) lp.point.triangle = skin_to_mesh[lp.point.triangle];
    if (lp.moved_pixels > 1.f && !lp.snapped_to_front) {
      std::cerr << "landmarks: point " << i << " (" << io::landmark_region(i) << ") fell "
                << (lp.moved_pixels > 0.02f * static_cast<float>(*size) ? "far " : "") << "off the mesh; moved "
                << lp.moved_pixels << " px to the nearest covered pixel\n";
    }
    result.points.push_back(lp.point);
    reprojected.push_back(cam->project(landmark_position(mesh, lp.point)));
  }
  if (Status s = validate_landmarks(mesh, result, mesh_path.string()); !s.ok()) return fail(kName, s);
  if (Status s = write_debug(points, reprojected); !s.ok()) return fail(kName, s);
  if (Status s = io::write_landmarks_json(result, *output); !s.ok()) return fail(kName, s);
  const auto t_end = Clock::now();

  std::cerr << std::fixed << std::setprecision(3) << "landmarks: wrote " << *output << " (face box "
            << face.box.x1 - face.box.x0 << " px wide in a " << *size << " px render); load " << seconds(t0, t_load)
            << " s, device " << seconds(t_load, t_device) << " s, render " << render_s << " s, ";
  if (!given) std::cerr << "video stage module " << module_s << " s, dlib model + detect " << detect_s << " s";
  if (view > 0) std::cerr << " (" << view + 1 << " views)";
  std::cerr << ", lift+write " << seconds(t_detect, t_end) << " s\n";
  if (truth) print_comparison(mesh, *cam, result, *truth, *mm_per_unit);
  return kExitOk;
}

const Register reg({kName, "find the 68 face landmarks of a mesh automatically (render + dlib)",
                    "usage: facexfer landmarks MESH -o MESH.landmarks.json [options]\n\n"
                    "Renders MESH (OBJ, glTF/GLB or rig folder: its neutral) from the front, offscreen on the\n"
                    "Vulkan device, finds the face and its 68 iBUG points with dlib (frontal face detector +\n"
                    "shape_predictor_68_face_landmarks.dat) and lifts each point onto the surface through a\n"
                    "triangle-id / barycentric render target; a point on background moves to the nearest\n"
                    "covered pixel. Writes the landmarks sidecar (triangle + barycentrics per point), which\n"
                    "load_rig picks up next to the mesh as <stem>.landmarks.json.\n\n"
                    "Fails (exit 1, nothing written) when no face is found in any view tried: dlib knows\n"
                    "human faces only; an animal face such as the Jeeliz fox needs its 68 points placed\n"
                    "by hand (--points).\n\n"
                    "options:\n"
                    "  -o, --output FILE    the landmarks JSON to write (atomically)\n"
                    "  --front X,Y,Z        the direction the face looks (default 0,0,1)\n"
                    "  --up X,Y,Z           the face's up direction (default 0,1,0). Without either, a face\n"
                    "                       not found in the default view is looked for in 7 more: turned\n"
                    "                       round (0,0,-1), Z up looking along -Y or +Y (Blender's front),\n"
                    "                       and the sides, up +Y or +Z; the view that found it is printed\n"
                    "  --meshes a,b         of a .glb/.gltf, only these meshes (node or mesh names, as\n"
                    "                       `facexfer info` lists them; default every mesh of its scene):\n"
                    "                       the same as transfer's --target-meshes, for the same vertices\n"
                    "  --texture IMG        a PNG/JPEG texture for the mesh's UVs (helps scans; default: the\n"
                    "                       mesh's own colour map, when all its materials show one)\n"
                    "  --size PIXELS        render size, square (default 1024)\n"
                    "  --perspective        perspective camera (default orthographic)\n"
                    "  --no-snap            lift each point exactly where dlib put it; by default a point that\n"
                    "                       sees through an opening (eye, lips) or past the jaw outline moves\n"
                    "                       a few pixels onto the surface in front (lift.h)\n"
                    "  --points FILE        68 points placed by hand instead of dlib's: JSON {\"size\": N,\n"
                    "                       \"points\": [[x, y], ...]}, pixels of the front render at --size N\n"
                    "                       (as `facexfer render --views front --size N` shows it)\n"
                    "  --debug-png FILE     the render with the detected points (red) and the lifted points\n"
                    "                       projected back (green)\n"
                    "  --compare FILE       known landmarks of MESH (e.g. ICT FaceKit's vertex_indices.json):\n"
                    "                       print the error per group (jaw, brows, nose, eyes, lips) in mm\n"
                    "  --mm-per-unit X      mesh units for --compare (default 10: ICT FaceKit is in cm)\n"
                    "  --model FILE         dlib shape predictor (default " +
                        std::string(sfm::kDefaultShapePredictorPath) +
                        ")\n"
                        "  --device X           Vulkan device: index or part of its name\n",
                    {"perspective", "no-snap"},
                    {"output", "front", "up", "texture", "size", "points", "debug-png", "compare", "mm-per-unit", "model",
                     "device", "meshes"},
                    run_landmarks});

}  // namespace
}  // namespace facexfer::cli
