// Wavefront OBJ: a fast hand-written reader (every error names the file and the line) and a
// writer that gives back the user's polygons.
//
// What the reader understands:
//   v x y z [w]            a vertex (w is ignored)
//   v x y z r g b [a]      a vertex with a colour; colours (0..1) are kept only when every vertex
//                          has one, because Mesh::C is all or nothing
//   vt u [v [w]]           a texture coordinate; kept only when every face corner has one
//   vn x y z               parsed and range-checked, then dropped (normals are recomputed where
//                          needed; Mesh has none)
//   f a b c ...            corners as v, v/vt, v//vn or v/vt/vn; indices are 1-based, negative
//                          ones count back from the last element read so far (-1 = the last).
//                          Quads and n-gons are fan-split from their first corner, in order, and
//                          Mesh::face_polygon / polygon_sizes record the split.
//   g name / o name        the following faces' vertices join the vertex group `name` (groups of
//                          the same name merge; groups without faces are dropped)
//   mtllib FILE            material libraries (io/mtl.h), found relative to the OBJ's folder
//   usemtl NAME            the following faces' material (Mesh::materials, face_material). Kept
//                          only when a library could be read; a missing library, or a name no
//                          library defines, is left out with a note (faces before any usemtl have
//                          no material)
//   #, s, l, p, vp and unknown statements are ignored.
// Errors, each "FILE:LINE: problem": unreadable file, malformed number, NaN or infinite
// coordinate, a vertex with < 3 coordinates, a face with < 3 corners or a cut-off corner
// ("1/2/"), index 0, an index out of range, no vertices at all. An error on a last line without
// its newline says that the file looks truncated.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "host/core/status.h"
#include "host/mesh/mesh.h"

namespace facexfer::io {

// Reads a whole mesh (positions, triangles + polygon split, UVs, colours, groups, materials
// with their textures). The result passes validate_mesh. A file with vertices but no faces is a
// valid point set. `notes`, when given, receives what was left out (a missing material library
// or texture); those are not errors.
Result<Mesh> read_obj(const std::filesystem::path& path, std::vector<std::string>* notes = nullptr);
// The same from text in memory; `name` stands for the file in messages. Material libraries are
// looked up in `material_dir`; empty: none are read (so the mesh has no materials).
Result<Mesh> parse_obj(std::string_view text, const std::string& name, const std::filesystem::path& material_dir = {},
                       std::vector<std::string>* notes = nullptr);

// Positions only (#V x 3, file order): what an expression OBJ of a known topology needs. Only
// `v` lines are parsed and checked; everything else is skipped unread, so this is several times
// faster than read_obj.
Result<MatrixX3f> read_obj_positions(const std::filesystem::path& path);
Result<MatrixX3f> parse_obj_positions(std::string_view text, const std::string& name);

// Writes `mesh` as OBJ: v (with colours when has_colors()), vt (when has_uv()), and f lines that
// give back the original polygons from face_polygon/polygon_sizes (a polygon whose triangles are
// no longer its fan split, e.g. after editing F, is written as its triangles). Floats are written
// in the shortest form that reads back to the same float, so write_obj -> read_obj is exact.
// Groups are not written (they are vertex sets, OBJ groups are face sets). A mesh with materials
// also gets write_obj_materials' library and images beside it (written first, so the OBJ never
// names a missing file), and usemtl lines. Atomic per file: on failure nothing is left at `path`.
// Precondition: validate_mesh(mesh) is ok.
Status write_obj(const Mesh& mesh, const std::filesystem::path& path);
// The text write_obj writes; `material_library`, when not empty and the mesh has materials, is
// named by mtllib and the faces get usemtl lines (a face without a material: "usemtl none").
std::string format_obj(const Mesh& mesh, const std::string& material_library = "");

// The mesh's materials as an MTL library `folder`/`stem`.mtl (the reverse of io/mtl.h: Kd and d
// from the base colour, Ns from the roughness, Pm, Ke, map_Kd, map_Ke, map_Bump -bm) and its
// images as files beside it, named as they came (skin.png), else `stem`_N.png/.jpg, each name
// once. Returns the library's file name. Precondition: mesh.has_materials().
Result<std::string> write_obj_materials(const Mesh& mesh, const std::filesystem::path& folder, const std::string& stem);

}  // namespace facexfer::io
