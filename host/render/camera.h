// Cameras for the offscreen renderer: where the mesh is seen from, how it is projected, and how a
// 3D point maps to a pixel (so that tests and the landmark lifter agree with the rasteriser).
//
// Frames:
//   model  -> world : RenderOptions::model (a rigid head motion; identity by default)
//   world  -> camera: Camera::camera_from_world, rigid; the camera looks along its -Z with +Y up
//                     and +X to the right (OpenGL's eye space)
//   camera -> pixels: orthographic or perspective; pixel coordinates have x to the right and y
//                     down, and the centre of pixel (column c, row r) is (c, r) (dlib's
//                     convention, so a detected landmark indexes the render targets directly).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "host/core/status.h"
#include "host/mesh/mesh.h"

namespace facexfer::render {

enum class Projection { kOrthographic, kPerspective };

struct Camera {
  int width = 512;   // pixels
  int height = 512;  // pixels
  Projection projection = Projection::kOrthographic;
  Eigen::Isometry3f camera_from_world = Eigen::Isometry3f::Identity();
  float ortho_height = 1.0f;   // orthographic: world units the image height spans
  float fov_y_degrees = 30.f;  // perspective: vertical field of view
  float near_depth = 0.01f;    // visible depth range along -Z of the camera (world units), near > 0
  float far_depth = 1000.f;

  // Camera space -> Vulkan clip space (x right, y down, depth 0..1 over [near, far]).
  Eigen::Matrix4f clip_from_camera() const;
  // Pixel coordinates (see above) of a camera-space point; z is ignored for orthographic.
  // Precondition for perspective: p.z() < 0 (in front of the camera).
  Eigen::Vector2f project_camera(const Eigen::Vector3f& p) const;
  // Pixel coordinates of a world point.
  Eigen::Vector2f project(const Eigen::Vector3f& world) const {
    return project_camera(camera_from_world * world);
  }
  // Checks sizes > 0, near < far, ortho_height > 0, 0 < fov < 180.
  Status validate() const;
};

// camera_from_world for a camera at `eye` looking at `target` with `up` roughly up.
// Precondition: eye != target and up not parallel to the view direction.
Eigen::Isometry3f look_at(const Eigen::Vector3f& eye, const Eigen::Vector3f& target, const Eigen::Vector3f& up);

struct FramingOptions {
  int width = 512, height = 512;
  Projection projection = Projection::kOrthographic;
  float fov_y_degrees = 20.f;  // perspective only
  float margin = 0.05f;        // empty border, as a fraction of the framed size on each side
  // Rotation of the view about `up`, degrees, positive turns the camera towards the mesh's
  // left (+X side when front = +Z): 0 = frontal, about 35 = a three-quarter view.
  float yaw_degrees = 0.f;
};

// A camera that sees `V` (#V x 3, world = model frame) from its front: it sits on the `front`
// side looking back along -front, with `up` (orthogonalised against front) pointing up in the
// image, and frames the whole bounding box of V (after the yaw) with the margin. The default
// front +Z, up +Y is the convention of ICT FaceKit and most face meshes.
// Errors: empty V, zero or parallel front/up, bad sizes.
Result<Camera> frame_mesh(const MatrixX3f& V, const Eigen::Vector3f& front, const Eigen::Vector3f& up,
                          const FramingOptions& options = {});

}  // namespace facexfer::render
