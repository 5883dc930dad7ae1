// The measures results are judged by (DESIGN §5). All shapes are #V x 3 in the same vertex order.
#pragma once

#include <string>
#include <vector>

#include "host/mesh/mesh.h"

namespace facexfer::eval {

// The paper's e3D (%): 100/N * sum_i |X_i - T_i| / |T_i|. It divides by the distance from the
// origin, so it is small even for a bad result: report it beside e_disp and the no-transfer
// baseline, never alone. Precondition: no T_i at the origin.
double e3d_percent(const MatrixX3f& X, const MatrixX3f& T);

// Displacement error (%): 100 * sum_i |X_i - T_i| / sum_i |T_i - T0_i|, with T0 the rest shape;
// "no transfer" (X = T0) scores 100. Returns 0 when T == T0 and X == T (nothing to move).
double e_disp_percent(const MatrixX3f& X, const MatrixX3f& T, const MatrixX3f& T0);

// Per-vertex distances |X_i - T_i|.
std::vector<float> distances(const MatrixX3f& X, const MatrixX3f& T);

struct ErrorStats {
  double mean = 0, p95 = 0, max = 0;
};
ErrorStats stats(std::vector<float> values);

// X aligned onto T by the least-squares similarity (Umeyama; rotation, translation and, if
// `with_scale`, uniform scale) - the "Procrustes-align" of the double-transfer protocol.
MatrixX3f procrustes_align(const MatrixX3f& X, const MatrixX3f& T, bool with_scale = true);

// A weighted combination of a rig's blendshapes (DESIGN §5: the paper's seven expressions are
// such combinations of ICT FaceKit shapes).
struct Expression {
  std::string name;
  std::vector<std::pair<std::string, float>> weights;  // blendshape name -> weight
};

// The paper's Table I expressions composed from ICT FaceKit shapes: surprise, kiss, pain, angry,
// sing, smile, sad.
const std::vector<Expression>& paper_expressions();

// sum_k w_k * delta_k over the named blendshapes (#V x 3). Error if a name is not in the rig.
Result<MatrixX3f> compose(const Rig& rig, const Expression& e);

}  // namespace facexfer::eval
