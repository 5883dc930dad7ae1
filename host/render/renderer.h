// The offscreen renderer: rasterises a Mesh on the project's Vulkan device (graphics pipeline,
// no window) into a shaded colour image plus geometry targets from which a pixel can be lifted
// exactly onto the surface: the triangle seen there and its barycentric coordinates.
//
// Shading: albedo * (0.25 + 0.75 * |n . l|) (a little ambient), two-sided Lambert with a light fixed in
// camera space (above, right and in front of the camera, so the face is lit like a photo) and
// smooth area-weighted vertex normals. Albedo: texture(uv) when a texture is given (the mesh
// needs UVs), else the vertex colours when the mesh has them, else a skin-like grey.
//
// Output is deterministic for a given input and device: the same mesh, camera and options give
// bit-identical images (one draw in triangle order, depth test LESS, so the first-drawn of two
// coincident triangles wins).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

#include "host/core/device.h"
#include "host/core/status.h"
#include "host/mesh/mesh.h"
#include "host/render/camera.h"
#include "host/render/vk_objects.h"

namespace facexfer::render {

// An RGBA8 image, rows top to bottom, 4 bytes per pixel, no padding. As a texture, row 0 is the
// top of the picture (as image files store it), which is texture coordinate v = 1 (the OBJ
// convention: v = 0 at the bottom).
struct ImageRGBA8 {
  int width = 0, height = 0;
  std::vector<uint8_t> pixels;  // 4 * width * height
};

struct RenderOptions {
  // Rigid motion of the mesh before the camera (model -> world), e.g. a head pose per frame of a
  // synthetic video.
  Eigen::Isometry3f model = Eigen::Isometry3f::Identity();
  Eigen::Vector3f skin = {0.80f, 0.67f, 0.58f};        // albedo without texture or colours
  Eigen::Vector3f background = {0.18f, 0.20f, 0.24f};  // colour where nothing is drawn
  bool use_vertex_colors = true;  // false: ignore Mesh::C and shade in `skin`
};

// What one render produces, all W*H row-major, row 0 at the top, pixel (c, r) at index r*W + c.
struct RenderImages {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;      // 4 per pixel; alpha is 255 on the mesh and 0 on background
  std::vector<int32_t> triangle;  // index into Mesh::F of the visible triangle, -1 = background
  // Barycentric coordinates (b1, b2) of the pixel centre's surface point with respect to corners
  // 1 and 2 of that triangle (corner 0 gets 1 - b1 - b2), perspective-correct; 0 on background.
  std::vector<float> bary;        // 2 per pixel
  std::vector<float> depth;       // distance along the camera's view axis, +inf on background

  bool inside(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  int32_t triangle_at(int x, int y) const { return triangle[static_cast<size_t>(y) * width + x]; }
  // The surface point seen at pixel (x, y): triangle + full barycentrics, or triangle -1 on
  // background. Precondition: inside(x, y).
  SurfacePoint surface_point(int x, int y) const;
  // The covered pixel nearest to (x, y) (Euclidean, ties: smallest row, then column), searching
  // at most `max_radius` pixels; nullopt when none. (x, y) itself when it is covered.
  std::optional<Eigen::Vector2i> nearest_covered(int x, int y, int max_radius) const;
};

// A mesh (and optional texture) uploaded once and drawn many times: the vertex buffer holds one
// vertex per triangle corner (position, smooth normal, UV, albedo), so the corner index gives the
// triangle id and the barycentric coordinates without geometry shaders or extensions. Must not
// outlive the Renderer that made it (an untextured mesh samples the renderer's 1x1 white image).
class GpuMesh {
 public:
  int64_t num_triangles() const { return num_triangles_; }

 private:
  friend class Renderer;
  GpuMesh() = default;
  HostBuffer vertices_;
  std::optional<Image> texture_;
  DescriptorPool pool_;
  VkDescriptorSet set_ = VK_NULL_HANDLE;  // freed with pool_
  int64_t num_triangles_ = 0;
};

class Renderer {
 public:
  // Builds the pipeline on `device`, whose queue must support graphics (lavapipe and the usual
  // GPU drivers put graphics and compute in one family; a compute-only family is an error that
  // says so). The renderer must not outlive the device.
  static Result<Renderer> create(const vk::Device& device);
  Renderer(Renderer&&) noexcept = default;
  Renderer& operator=(Renderer&&) noexcept = default;
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;
  ~Renderer() = default;

  // Uploads `mesh` (validate_mesh must pass) and, when non-null, its texture (the mesh needs
  // UVs then). `use_vertex_colors` and `skin` as in RenderOptions, fixed at upload.
  Result<GpuMesh> upload(const Mesh& mesh, const ImageRGBA8* texture = nullptr,
                         const RenderOptions& options = {}) const;

  // Renders into images of camera.width x camera.height. Targets are kept between calls of the
  // same size. Not thread-safe.
  Result<RenderImages> render(const GpuMesh& mesh, const Camera& camera, const RenderOptions& options = {});
  // upload + render, for one-off images.
  Result<RenderImages> render(const Mesh& mesh, const Camera& camera, const RenderOptions& options = {},
                              const ImageRGBA8* texture = nullptr);

 private:
  Renderer() = default;
  Status ensure_targets(int width, int height);

  struct Targets {
    int width = 0, height = 0;
    std::optional<Image> color, triangle, bary, depth, zbuffer;
    Framebuffer framebuffer;
    std::optional<HostBuffer> readback;  // all four colour targets, back to back
  };

  const vk::Device* device_ = nullptr;
  DescriptorSetLayout set_layout_;
  PipelineLayout layout_;
  RenderPass render_pass_;
  Pipeline pipeline_;
  Sampler sampler_;
  std::optional<Image> white_;  // 1x1 texture for untextured meshes
  std::unique_ptr<Targets> targets_;
};

// Smooth vertex normals (#V x 3, unit; area-weighted face normals; zero for unused vertices).
MatrixX3f smooth_vertex_normals(const Mesh& mesh);

}  // namespace facexfer::render
