// facexfer render: PNG previews of a mesh (front and three-quarter views side by side), shaded,
// with its texture or vertex colours, optionally with its landmarks drawn.
#include <chrono>
#include <iostream>
#include <sstream>

#include "host/cli/cli.h"
#include "host/core/context.h"
#include "host/core/file_util.h"
#include "host/io/rig.h"
#include "host/render/camera.h"
#include "host/render/image_io.h"
#include "host/render/renderer.h"

namespace facexfer::cli {
namespace {

constexpr const char* kName = "render";

Result<float> view_yaw(const std::string& name) {
  if (name == "front") return 0.f;
  if (name == "three-quarter") return 35.f;
  if (name == "profile") return 90.f;
  if (name == "back") return 180.f;
  return error("unknown view '" + name + "' (front, three-quarter, profile, back)");
}

int run_render(const Args& args) {
  const Command& self = commands().at(kName);
  if (args.positional().size() != 1)
    return usage_error(self, "expected one MESH, got " + std::to_string(args.positional().size()));
  auto output = args.get("output");
  if (!output) return usage_error(self, "missing -o VIEW.png");
  if (io::lower_extension(*output) != ".png") return usage_error(self, "the output must be a .png file");
  auto front = parse_vec3(args.get_or("front", "0,0,1"), "front");
  if (!front.ok()) return usage_error(self, front.status().message());
  auto up = parse_vec3(args.get_or("up", "0,1,0"), "up");
  if (!up.ok()) return usage_error(self, up.status().message());
  auto size = args.get_int("size", 768);
  if (!size.ok() || *size < 16 || *size > 8192) return usage_error(self, "--size must be 16..8192");
  std::vector<float> yaws;
  {
    std::stringstream ss(args.get_or("views", "front,three-quarter"));
    for (std::string v; std::getline(ss, v, ',');) {
      auto yaw = view_yaw(v);
      if (!yaw.ok()) return usage_error(self, yaw.status().message());
      yaws.push_back(*yaw);
    }
    if (yaws.empty()) return usage_error(self, "--views is empty");
  }
  if (Status s = check_outputs(args, {"output"}); !s.ok()) return fail(kName, s);

  const auto t0 = std::chrono::steady_clock::now();
  io::LoadRigOptions lo;
  if (auto lm = args.get("landmarks-file")) lo.landmarks = *lm;
  if (auto m = args.get("meshes")) lo.meshes = split_names(*m);
  auto rig = io::load_rig(args.positional()[0], lo);
  if (!rig.ok()) return fail(kName, rig.status());
  const Mesh& mesh = rig->neutral;
  const bool draw_landmarks = args.flag("landmarks") || args.get("landmarks-file").has_value();
  if (draw_landmarks && rig->landmarks.empty())
    return fail(kName, error("--landmarks: " + args.positional()[0] +
                             " has no landmarks (no sidecar, none in the file; give --landmarks-file)"));
  auto texture_or = render_texture(args, mesh, kName);
  if (!texture_or.ok()) return fail(kName, texture_or.status());
  const std::optional<render::ImageRGBA8>& texture = *texture_or;

  auto ctx = vk::Context::create(args.get_or("device", ""));
  if (!ctx.ok()) return fail(kName, ctx.status());
  std::cerr << "[device] " << ctx->device->info().name << "\n";
  auto renderer = render::Renderer::create(*ctx->device);
  if (!renderer.ok()) return fail(kName, renderer.status());
  render::RenderOptions ro;
  auto gpu = renderer->upload(mesh, texture ? &*texture : nullptr, ro);
  if (!gpu.ok()) return fail(kName, gpu.status());
  const auto t1 = std::chrono::steady_clock::now();

  const MatrixX3f lm = draw_landmarks ? landmark_positions(mesh, rig->landmarks) : MatrixX3f();
  std::vector<render::ImageRGBA8> views;
  for (float yaw : yaws) {
    render::FramingOptions fo;
    fo.width = fo.height = static_cast<int>(*size);
    fo.yaw_degrees = yaw;
    fo.projection = args.flag("perspective") ? render::Projection::kPerspective : render::Projection::kOrthographic;
    auto cam = render::frame_mesh(mesh.V, *front, *up, fo);
    if (!cam.ok()) return usage_error(self, cam.status().message());
    auto images = renderer->render(*gpu, *cam, ro);
    if (!images.ok()) return fail(kName, images.status());
    render::ImageRGBA8 view = render::color_image(*images);
    for (size_t i = 3; i < view.pixels.size(); i += 4) view.pixels[i] = 255;  // opaque background
    if (draw_landmarks) {
      // Landmarks hidden behind the surface (e.g. the far cheek in a three-quarter view) are
      // drawn dark, so the preview shows which side they are on.
      std::vector<Eigen::Vector2f> seen, hidden;
      const float tolerance = 0.01f * cam->far_depth;
      for (Eigen::Index i = 0; i < lm.rows(); ++i) {
        const Eigen::Vector3f pc = cam->camera_from_world * Eigen::Vector3f(lm.row(i));
        const Eigen::Vector2f px = cam->project_camera(pc);
        const int x = static_cast<int>(std::lround(px.x())), y = static_cast<int>(std::lround(px.y()));
        const bool visible =
            images->inside(x, y) && images->depth[static_cast<size_t>(y) * images->width + x] >= -pc.z() - tolerance;
        (visible ? seen : hidden).push_back(px);
      }
      const float radius = std::max(1.5f, static_cast<float>(*size) / 300.f);
      render::draw_points(view, hidden, radius, {0.35f, 0.05f, 0.05f});
      render::draw_points(view, seen, radius, {1.f, 0.1f, 0.1f});
    }
    views.push_back(std::move(view));
  }
  const render::ImageRGBA8 sheet = render::side_by_side(views);
  if (Status s = render::write_png(sheet, *output); !s.ok()) return fail(kName, s);
  const auto t2 = std::chrono::steady_clock::now();
  std::cerr << "render: wrote " << *output << " (" << sheet.width << "x" << sheet.height << ", " << views.size()
            << " view(s)); load+upload " << std::chrono::duration<double>(t1 - t0).count() << " s, render+write "
            << std::chrono::duration<double>(t2 - t1).count() << " s\n";
  return kExitOk;
}

const Register reg({kName, "write PNG previews of a mesh (front and three-quarter views, optional landmarks)",
                    "usage: facexfer render MESH -o VIEW.png [options]\n\n"
                    "Renders MESH (an OBJ, a glTF/GLB or a rig folder; its neutral) offscreen on the Vulkan\n"
                    "device and writes the views side by side as one PNG. Shading: Lambert with a little\n"
                    "ambient; the texture when --texture is given (the mesh needs UVs), else the mesh's own\n"
                    "colour map when all its materials show one, else the vertex colours when the mesh has\n"
                    "them, else a skin-like grey.\n\n"
                    "options:\n"
                    "  -o, --output FILE    the PNG to write (atomically)\n"
                    "  --views LIST         comma-separated: front, three-quarter (35 deg towards the mesh's\n"
                    "                       left), profile, back (default front,three-quarter)\n"
                    "  --size N             pixels per view, square (default 768)\n"
                    "  --texture IMG        a PNG/JPEG texture for the mesh's UVs (default: the mesh's own\n"
                    "                       colour map, when all its materials show one)\n"
                    "  --meshes a,b         of a .glb/.gltf, only these meshes (node or mesh names)\n"
                    "  --landmarks          draw the mesh's landmarks (its sidecar MESH.landmarks.json or the\n"
                    "                       ones in the file); hidden ones are drawn dark\n"
                    "  --landmarks-file F   draw the landmarks of F instead\n"
                    "  --front X,Y,Z        the direction the face looks (default 0,0,1)\n"
                    "  --up X,Y,Z           the face's up direction (default 0,1,0)\n"
                    "  --perspective        perspective camera (default orthographic)\n"
                    "  --device X           Vulkan device: index or part of its name\n",
                    {"landmarks", "perspective"},
                    {"output", "views", "size", "texture", "landmarks-file", "front", "up", "device", "meshes"},
                    run_render});

}  // namespace
}  // namespace facexfer::cli
