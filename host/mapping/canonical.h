// The canonical frame (DESIGN §3): a similarity transform taking a mesh's 68 landmarks onto the
// built-in template (face_template.h), so that every face looks along +Z with +Y up at one scale.
#pragma once

#include <Eigen/Core>

#include "host/core/status.h"
#include "host/mesh/mesh.h"

namespace facexfer::mapping {

// x_canonical = scale * rotation * x + translation.
struct Similarity {
  double scale = 1;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Matrix4d matrix() const;  // the homogeneous 4 x 4 form
  Similarity inverse() const;
  // #N x 3 points mapped (computed in double, stored as float).
  MatrixX3f apply(const MatrixX3f& points) const;
};

// Umeyama's least-squares similarity (with scaling, proper rotation) taking `landmarks`
// (#68 x 3, mesh units) onto template_landmarks(). Errors: not 68 rows, non-finite values, or
// landmarks that span no area (all on a line), for which no frame exists.
Result<Similarity> canonical_frame(const MatrixX3f& landmarks);

}  // namespace facexfer::mapping
