// The built-in face template of the mapping stage (DESIGN §3): a frontal 68-point 3D landmark
// template (the canonical frame every mesh is aligned to) and the super-triangles over the 68
// landmark indices. Both are version-controlled data in face_template.cpp.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "host/mesh/mesh.h"

namespace facexfer::mapping {

// Number of super-triangles (regions).
constexpr int kNumSuperTriangles = 97;

// The template's 68 landmarks (#68 x 3, cm): ICT FaceKit's generic neutral landmark vertices minus
// their centroid. The face looks along +Z with +Y up; the subject's right (landmarks 0-8, 17-21,
// 36-41) is at -X.
const MatrixX3f& template_landmarks();

// #kNumSuperTriangles x 3 landmark indices (iBUG order), counter-clockwise in the template's XY
// plane (seen from +Z). Design (plotted from the template, see tests/mapping/super_triangles_test):
//  - the upper lip is a band of triangles between the outer ring 48-54 and the inner ring 60-64,
//    the lower lip a band between 54-59,48 and 64-67,60; the two bands meet only along the
//    mouth-corner segments 48-60 and 54-64, and the mouth opening (polygon 60-67) is not covered;
//  - each upper lid (36-39 / 42-45) is fanned to its brow, each lower lid (39-41,36 / 42,47-45)
//    to the cheek and nose, and the eye openings (36-41, 42-47) are not covered;
//  - together they tile the convex hull of the 68 template points minus the three openings,
//    without overlap.
// So no piece holds both an upper-lip and a lower-lip landmark, nor an upper- and a lower-lid one.
const MatrixX3i& super_triangles();

// Landmark index sets of the openings' sides, for tests and reports.
constexpr std::array<int, 8> kUpperLipLandmarks = {49, 50, 51, 52, 53, 61, 62, 63};
constexpr std::array<int, 8> kLowerLipLandmarks = {55, 56, 57, 58, 59, 65, 66, 67};
constexpr std::array<int, 4> kUpperLidLandmarks = {37, 38, 43, 44};
constexpr std::array<int, 4> kLowerLidLandmarks = {40, 41, 46, 47};

// Which side of an opening super-triangle r lies on: +1 upper lip, -1 lower lip, 0 neither
// (a triangle of the lip bands or touching the mouth opening's sides).
int lip_side(int region);
// +1 upper lid, -1 lower lid, 0 neither (a triangle with a lid landmark other than the corners).
int lid_side(int region);

}  // namespace facexfer::mapping
