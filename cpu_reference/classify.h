// CPU reference (the specification) of shaders/classify.comp: which super-triangle contains each
// point's XY projection in the canonical frame (paper Eq. 2), and its barycentric coordinates.
#pragma once

#include <cstdint>
#include <vector>

#include "host/mesh/mesh.h"

namespace facexfer::ref {

// Edge function of the directed edge (i, j) at p, Eq. 2, evaluated for the ordered pair
// lo = min(i, j), hi = max(i, j) and negated when i > j, so that the two triangles sharing an
// edge see exactly opposite values (no crack and no double cover between them, except on the
// edge itself):  E = (c_hi.x - c_lo.x) * (p.y - c_lo.y) - (c_hi.y - c_lo.y) * (p.x - c_lo.x).
// Only IEEE float subtractions and products, in this order and without fused multiply-add
// (the shader marks them `precise`), so CPU and GPU agree bit for bit.
float edge_function(const MatrixX2f& corners, int32_t i, int32_t j, float px, float py);

// points: #N x 3 positions in the canonical frame; only their XY is tested, and only for points
// with z >= min_z (a depth gate: the XY projection of a whole head would otherwise put the back of
// the head and the neck behind the jaw into the face's triangles); the others get -1. corners: #L x 2 XY positions of the landmarks. triangles: #T x 3
// landmark indices in [0, #L). Outputs (resized): label #N, bary #N x 3.
// A triangle (a, b, c) has sign s = sign(E_ab(c)) (s = 0: degenerate, it contains nothing) and
// contains p when s*E_bc(p) >= 0, s*E_ca(p) >= 0 and s*E_ab(p) >= 0 (closed: edges and corners
// belong to it). Tie rule: p takes the lowest index of the triangles containing it; -1 when
// none does. Barycentrics of p in its triangle (weights of a, b, c):
//   (E_bc, E_ca, E_ab) / (E_bc + E_ca + E_ab); (0, 0, 0) where label is -1.
void classify(const MatrixX3f& points, float min_z, const MatrixX2f& corners, const MatrixX3i& triangles,
              std::vector<int32_t>& label, MatrixX3f& bary);

}  // namespace facexfer::ref
