#include "host/io/landmarks_json.h"

#include <charconv>
#include <cmath>

#include "host/core/file_util.h"
#include "host/io/internal/json_landmarks.h"

namespace facexfer::io {

const char* landmark_region(int i) {
  if (i < 0 || i >= kNumLandmarks) return "not an iBUG landmark";
  if (i <= 16) return "jaw";
  if (i <= 21) return "right brow";  // the subject's right, the iBUG convention
  if (i <= 26) return "left brow";
  if (i <= 35) return "nose";
  if (i <= 41) return "right eye";
  if (i <= 47) return "left eye";
  if (i <= 59) return "outer lips";
  return "inner lips";
}

namespace internal {

namespace {
std::string which(size_t i) {
  return "landmark " + std::to_string(i) + " (" + landmark_region(static_cast<int>(i)) + ")";
}
}  // namespace

Result<Landmarks> landmarks_from_json(const nlohmann::json& a, const std::string& name) {
  if (!a.is_array()) return error(name + ": landmarks must be an array of " + std::to_string(kNumLandmarks) + " entries");
  if (a.size() != static_cast<size_t>(kNumLandmarks))
    return error(name + ": " + std::to_string(a.size()) + " landmarks, expected " + std::to_string(kNumLandmarks) +
                 " (the iBUG 68-point convention)");
  Landmarks lm;
  lm.points.resize(a.size());
  for (size_t i = 0; i < a.size(); ++i) {
    const nlohmann::json& e = a[i];
    SurfacePoint& p = lm.points[i];
    auto as_index = [&](const nlohmann::json& v, const char* key, int32_t& out) -> Status {
      if (!v.is_number_integer()) return error(name + ": " + which(i) + ": \"" + key + "\" must be an integer index");
      const int64_t x = v.get<int64_t>();
      if (x < 0 || x > INT32_MAX)
        return error(name + ": " + which(i) + " has " + key + " " + std::to_string(x) + ", out of range");
      out = static_cast<int32_t>(x);
      return ok_status();
    };
    if (e.is_number()) {
      FX_RETURN_IF_ERROR(as_index(e, "vertex", p.vertex));
    } else if (e.is_object() && e.contains("vertex")) {
      FX_RETURN_IF_ERROR(as_index(e["vertex"], "vertex", p.vertex));
    } else if (e.is_object() && e.contains("triangle")) {
      FX_RETURN_IF_ERROR(as_index(e["triangle"], "triangle", p.triangle));
      const auto it = e.find("bary");
      if (it == e.end() || !it->is_array() || it->size() != 3)
        return error(name + ": " + which(i) + ": a triangle point needs \"bary\": [a, b, c]");
      for (int c = 0; c < 3; ++c) {
        if (!(*it)[static_cast<size_t>(c)].is_number())
          return error(name + ": " + which(i) + ": barycentric coordinates must be numbers");
        p.bary[c] = (*it)[static_cast<size_t>(c)].get<float>();
      }
    } else {
      return error(name + ": " + which(i) + " must be a vertex index, {\"vertex\": i} or {\"triangle\": t, \"bary\": [a, b, c]}");
    }
  }
  return lm;
}

Status check_landmarks(const Landmarks& lm, const Mesh& mesh, const std::string& name) {
  if (lm.empty()) return ok_status();
  if (lm.points.size() != static_cast<size_t>(kNumLandmarks))
    return error(name + ": " + std::to_string(lm.points.size()) + " landmarks, expected " + std::to_string(kNumLandmarks));
  for (size_t i = 0; i < lm.points.size(); ++i) {
    const SurfacePoint& p = lm.points[i];
    if (p.triangle >= 0) {
      if (p.triangle >= mesh.num_faces())
        return error(name + ": " + which(i) + " is on triangle " + std::to_string(p.triangle) + ", out of range [0, " +
                     std::to_string(mesh.num_faces()) + ") of the mesh's triangles");
      const float sum = p.bary.sum();
      // Barycentrics a little outside [0, 1] are rounding in someone's writer; far outside is a
      // point off the triangle, which no landmark should be.
      if (!p.bary.allFinite() || std::fabs(sum - 1.0f) > 1e-3f || p.bary.minCoeff() < -1e-3f)
        return error(name + ": " + which(i) + " has barycentric coordinates (" + std::to_string(p.bary[0]) + ", " +
                     std::to_string(p.bary[1]) + ", " + std::to_string(p.bary[2]) +
                     "), expected non-negative values summing to 1");
    } else if (p.vertex < 0 || p.vertex >= mesh.num_vertices()) {
      return error(name + ": " + which(i) + " is vertex " + std::to_string(p.vertex) + ", out of range [0, " +
                   std::to_string(mesh.num_vertices()) + ") of the mesh's vertices");
    }
  }
  return ok_status();
}

namespace {
// The double nearest the float's shortest decimal form: 0.2f is written "0.2", not
// "0.20000000298023224", and still reads back to the same float.
double short_double(float x) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, x);
  double d = x;
  std::from_chars(buf, r.ptr, d);
  return d;
}
}  // namespace

nlohmann::json landmarks_to_json(const Landmarks& lm) {
  nlohmann::json a = nlohmann::json::array();
  for (const SurfacePoint& p : lm.points) {
    if (p.triangle >= 0)
      a.push_back({{"triangle", p.triangle}, {"bary", {short_double(p.bary[0]), short_double(p.bary[1]), short_double(p.bary[2])}}});
    else
      a.push_back({{"vertex", p.vertex}});
  }
  return a;
}

}  // namespace internal

Result<Landmarks> parse_landmarks_json(std::string_view text, const std::string& name, const Mesh& mesh) {
  nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return error(name + ": not valid JSON");
  const nlohmann::json* a = &j;
  if (j.is_object()) {
    if (j.contains("landmarks")) {
      a = &j["landmarks"];
    } else if (j.contains("idx_to_landmark_verts")) {  // ICT FaceKit's vertex_indices.json
      a = &j["idx_to_landmark_verts"];
    } else {
      return error(name + ": no \"landmarks\" array (expected {\"landmarks\": [...]} or an array of 68 vertex indices)");
    }
  }
  FX_ASSIGN_OR_RETURN(Landmarks lm, internal::landmarks_from_json(*a, name));
  FX_RETURN_IF_ERROR(internal::check_landmarks(lm, mesh, name));
  return lm;
}

Result<Landmarks> read_landmarks_json(const std::filesystem::path& path, const Mesh& mesh) {
  FX_ASSIGN_OR_RETURN(std::string text, read_file(path));
  return parse_landmarks_json(text, path.string(), mesh);
}

std::string format_landmarks_json(const Landmarks& lm) {
  // One landmark per line: the file is small and people read and edit it.
  std::string out = "{\n  \"format\": \"facexfer-landmarks\",\n  \"convention\": \"ibug68\",\n  \"landmarks\": [\n";
  const nlohmann::json a = internal::landmarks_to_json(lm);
  for (size_t i = 0; i < a.size(); ++i) out += "    " + a[i].dump() + (i + 1 < a.size() ? ",\n" : "\n");
  out += "  ]\n}\n";
  return out;
}

Status write_landmarks_json(const Landmarks& lm, const std::filesystem::path& path) {
  if (lm.points.size() != static_cast<size_t>(kNumLandmarks))
    return error(path.string() + ": cannot write " + std::to_string(lm.points.size()) + " landmarks, expected " +
                 std::to_string(kNumLandmarks));
  return write_file_atomically(path, format_landmarks_json(lm));
}

}  // namespace facexfer::io
