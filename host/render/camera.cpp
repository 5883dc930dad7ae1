#include "host/render/camera.h"

#include <algorithm>
#include <cmath>

namespace facexfer::render {

namespace {
constexpr float kPi = 3.14159265358979f;
}

Eigen::Matrix4f Camera::clip_from_camera() const {
  const float aspect = static_cast<float>(width) / static_cast<float>(height);
  const float n = near_depth, f = far_depth;
  Eigen::Matrix4f m = Eigen::Matrix4f::Zero();
  if (projection == Projection::kOrthographic) {
    m(0, 0) = 2.f / (ortho_height * aspect);
    m(1, 1) = -2.f / ortho_height;  // Vulkan's framebuffer y points down
    m(2, 2) = -1.f / (f - n);       // depth = (-z - n) / (f - n)
    m(2, 3) = -n / (f - n);
    m(3, 3) = 1.f;
  } else {
    const float t = 1.f / std::tan(0.5f * fov_y_degrees * kPi / 180.f);
    m(0, 0) = t / aspect;
    m(1, 1) = -t;
    m(2, 2) = -f / (f - n);  // depth = f/(f-n) * (1 - n/(-z)): 0 at near, 1 at far
    m(2, 3) = -f * n / (f - n);
    m(3, 2) = -1.f;
  }
  return m;
}

Eigen::Vector2f Camera::project_camera(const Eigen::Vector3f& p) const {
  const Eigen::Vector4f c = clip_from_camera() * p.homogeneous();
  const float x = c.x() / c.w(), y = c.y() / c.w();
  // NDC -1..1 covers the framebuffer edge to edge; pixel centres sit at half-integers there,
  // which the -0.5 turns into the integer pixel-index convention.
  return {(x + 1.f) * 0.5f * static_cast<float>(width) - 0.5f, (y + 1.f) * 0.5f * static_cast<float>(height) - 0.5f};
}

Status Camera::validate() const {
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384) {
    return error("camera image size " + std::to_string(width) + "x" + std::to_string(height) +
                 " is out of range (1..16384)");
  }
  if (!(near_depth > 0.f && far_depth > near_depth)) return error("camera needs 0 < near < far");
  if (projection == Projection::kOrthographic && !(ortho_height > 0.f)) {
    return error("orthographic camera needs ortho_height > 0");
  }
  if (projection == Projection::kPerspective && !(fov_y_degrees > 0.f && fov_y_degrees < 180.f)) {
    return error("perspective camera needs 0 < fov < 180 degrees");
  }
  return ok_status();
}

Eigen::Isometry3f look_at(const Eigen::Vector3f& eye, const Eigen::Vector3f& target, const Eigen::Vector3f& up) {
  const Eigen::Vector3f z = (eye - target).normalized();  // the camera looks along -z
  const Eigen::Vector3f x = up.cross(z).normalized();
  const Eigen::Vector3f y = z.cross(x);
  Eigen::Matrix3f r;
  r.row(0) = x.transpose();
  r.row(1) = y.transpose();
  r.row(2) = z.transpose();
  Eigen::Isometry3f m = Eigen::Isometry3f::Identity();
  m.linear() = r;
  m.translation() = -r * eye;
  return m;
}

Result<Camera> frame_mesh(const MatrixX3f& V, const Eigen::Vector3f& front, const Eigen::Vector3f& up,
                          const FramingOptions& options) {
  if (V.rows() == 0) return error("cannot frame an empty mesh");
  if (!(front.norm() > 0.f) || !(up.norm() > 0.f)) return error("front and up must be non-zero vectors");
  const Eigen::Vector3f f0 = front.normalized();
  Eigen::Vector3f u = up - up.dot(f0) * f0;
  if (u.norm() < 1e-3f * up.norm()) return error("up must not be parallel to front");
  u.normalize();
  const Eigen::Vector3f f = Eigen::AngleAxisf(options.yaw_degrees * kPi / 180.f, u) * f0;
  const Eigen::Vector3f r = u.cross(f);

  // Extent of V in the view's axes.
  Eigen::Matrix3f axes;
  axes.col(0) = r;
  axes.col(1) = u;
  axes.col(2) = f;
  const Eigen::Matrix<float, Eigen::Dynamic, 3> local = V * axes;
  const Eigen::Vector3f lo = local.colwise().minCoeff(), hi = local.colwise().maxCoeff();
  const Eigen::Vector3f mid = 0.5f * (lo + hi), ext = hi - lo;
  const float diag = std::max(ext.norm(), 1e-6f);

  Camera cam;
  cam.width = options.width;
  cam.height = options.height;
  cam.projection = options.projection;
  const float aspect = static_cast<float>(options.width) / static_cast<float>(std::max(1, options.height));
  const float framed = std::max({ext.y(), ext.x() / aspect, 1e-6f}) * (1.f + 2.f * options.margin);
  float distance;  // from the eye to the bounding box's front plane
  if (options.projection == Projection::kOrthographic) {
    cam.ortho_height = framed;
    distance = diag;
  } else {
    cam.fov_y_degrees = options.fov_y_degrees;
    distance = 0.5f * framed / std::tan(0.5f * options.fov_y_degrees * kPi / 180.f);
  }
  const Eigen::Vector3f eye = axes * Eigen::Vector3f(mid.x(), mid.y(), hi.z() + distance);
  const Eigen::Vector3f target = axes * Eigen::Vector3f(mid.x(), mid.y(), mid.z());
  cam.camera_from_world = look_at(eye, target, u);
  cam.near_depth = 0.5f * distance;
  cam.far_depth = distance + ext.z() + 0.5f * diag;
  FX_RETURN_IF_ERROR(cam.validate());
  return cam;
}

}  // namespace facexfer::render
