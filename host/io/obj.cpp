#include "host/io/obj.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <vector>

#include "host/core/file_util.h"
#include "host/io/mtl.h"

namespace facexfer::io {

namespace {

inline bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

inline const char* skip_blanks(const char* p, const char* e) {
  while (p < e && is_blank(*p)) ++p;
  return p;
}

inline const char* token_end(const char* p, const char* e) {
  while (p < e && !is_blank(*p)) ++p;
  return p;
}

// Walks the text line by line and formats "name:line: problem" errors. The last line of a file
// that does not end in a newline is where a truncated download or copy stops, so errors there
// say so.
class LineReader {
 public:
  LineReader(std::string_view text, const std::string& name)
      : p_(text.data()), end_(text.data() + text.size()), name_(name),
        unterminated_(!text.empty() && text.back() != '\n') {}

  // The next line without its newline (and without a trailing '\r'); false at the end.
  bool next(const char*& b, const char*& e) {
    if (p_ >= end_) return false;
    ++line_;
    const char* nl = static_cast<const char*>(std::memchr(p_, '\n', static_cast<size_t>(end_ - p_)));
    b = p_;
    e = nl ? nl : end_;
    p_ = nl ? nl + 1 : end_;
    if (e > b && e[-1] == '\r') --e;
    return true;
  }

  int64_t line() const { return line_; }
  bool at_last_line() const { return p_ >= end_; }

  Status fail(const std::string& problem) const { return fail_at(line_, problem, at_last_line()); }
  Status fail_at(int64_t line, const std::string& problem, bool last = false) const {
    std::string m = name_ + ":" + std::to_string(line) + ": " + problem;
    if (last && unterminated_) m += " (the file ends in the middle of this line: is it truncated?)";
    return error(m);
  }

 private:
  const char* p_;
  const char* end_;
  const std::string& name_;
  bool unterminated_;
  int64_t line_ = 0;
};

std::string quote(const char* b, const char* e) { return "'" + std::string(b, e) + "'"; }

// Parses the float token at [b, e) (e = the token's end). `what` names the value in messages.
// from_chars does not take a leading '+', which some exporters write, so it is skipped here.
Status parse_float(const LineReader& lr, const char* b, const char* e, const char* what, float& out) {
  const char* s = b;
  if (s < e && *s == '+' && s + 1 < e && (std::isdigit(static_cast<unsigned char>(s[1])) || s[1] == '.')) ++s;
  auto [ptr, ec] = std::from_chars(s, e, out);
  if (ec == std::errc::result_out_of_range) {
    // Underflow (1e-50) is a zero in any practical mesh; overflow would be an infinite value.
    double d = 0;
    auto r = std::from_chars(s, e, d);
    if (r.ptr == e && r.ec == std::errc() && std::fabs(d) < 1.0) {
      out = 0.0f;
      return ok_status();
    }
    return lr.fail(std::string(what) + " " + quote(b, e) + " is too large for a float (it would be infinite)");
  }
  if (ec != std::errc() || ptr != e) return lr.fail(std::string("malformed number ") + quote(b, e) + " in " + what);
  if (std::isnan(out)) return lr.fail(std::string(what) + " is NaN (" + quote(b, e) + ")");
  if (std::isinf(out)) return lr.fail(std::string(what) + " is infinite (" + quote(b, e) + ")");
  return ok_status();
}

// Reads up to `max` floats from the rest of a line into `out`; returns how many via `count`.
Status parse_floats(const LineReader& lr, const char* p, const char* e, const char* what, float* out, int max,
                    int& count) {
  count = 0;
  for (p = skip_blanks(p, e); p < e; p = skip_blanks(p, e)) {
    const char* te = token_end(p, e);
    if (*p == '#') break;  // a trailing comment
    if (count == max)
      return lr.fail(std::string("too many values on a ") + what + " line (at most " + std::to_string(max) +
                     ", got more at " + quote(p, te) + ")");
    FX_RETURN_IF_ERROR(parse_float(lr, p, te, what, out[count]));
    ++count;
    p = te;
  }
  return ok_status();
}

struct Corner {
  int64_t v = 0, vt = 0, vn = 0;  // raw OBJ indices (1-based, or negative = relative)
  bool has_vt = false, has_vn = false;
};

// Parses one face corner token "v", "v/vt", "v//vn" or "v/vt/vn" at [b, e).
Status parse_corner(const LineReader& lr, const char* b, const char* e, Corner& c) {
  auto parse_index = [e](const char*& p, int64_t& out) {
    const char* s = p;
    if (s < e && *s == '+') ++s;
    auto [ptr, ec] = std::from_chars(s, e, out);
    if (ec != std::errc()) return false;
    p = ptr;
    return true;
  };
  c = Corner{};
  const char* p = b;
  bool ok = parse_index(p, c.v);
  if (ok && p < e && *p == '/') {
    ++p;
    if (p < e && *p == '/') {
      ++p;
      ok = c.has_vn = parse_index(p, c.vn);
    } else {
      ok = c.has_vt = parse_index(p, c.vt);
      if (ok && p < e && *p == '/') {
        ++p;
        ok = c.has_vn = parse_index(p, c.vn);
      }
    }
  }
  if (!ok || p != e) {
    if (e[-1] == '/') return lr.fail("face corner " + quote(b, e) + " is cut off after '/'");
    return lr.fail("malformed face corner " + quote(b, e) + " (expected v, v/vt, v//vn or v/vt/vn)");
  }
  return ok_status();
}

// A forward reference (an index past what has been read so far) can only be checked at the end.
struct ForwardRef {
  int64_t index;  // 0-based
  int64_t line;
};

// Turns a raw 1-based / negative OBJ index into a 0-based one, given `count` elements read so far.
Status resolve_index(const LineReader& lr, int64_t raw, int64_t count, const char* kind, const char* b,
                     const char* e, std::vector<ForwardRef>& forward, int32_t& out) {
  int64_t idx;
  if (raw == 0) return lr.fail("face corner " + quote(b, e) + " has " + kind + " index 0 (OBJ indices start at 1)");
  if (raw < 0) {
    idx = count + raw;
    if (idx < 0)
      return lr.fail("face corner " + quote(b, e) + ": relative " + kind + " index " + std::to_string(raw) +
                     " points before the first " + kind + " (only " + std::to_string(count) + " so far)");
  } else {
    idx = raw - 1;
    if (idx > std::numeric_limits<int32_t>::max() - 1)
      return lr.fail("face corner " + quote(b, e) + ": " + kind + " index " + std::to_string(raw) + " is out of range");
    if (idx >= count) forward.push_back({idx, lr.line()});
  }
  out = static_cast<int32_t>(idx);
  return ok_status();
}

Status check_forward(const LineReader& lr, const std::vector<ForwardRef>& forward, int64_t count, const char* kind,
                     const char* kinds) {
  for (const ForwardRef& f : forward)
    if (f.index >= count)
      return lr.fail_at(f.line, std::string("face ") + kind + " index " + std::to_string(f.index + 1) +
                                    " is out of range (the file has " + std::to_string(count) + " " +
                                    (count == 1 ? kind : kinds) + ")");
  return ok_status();
}

// The usemtl names as materials from the libraries (first definition wins). Materials only
// where a library was found: a name alone says nothing of how the surface looks, and a mesh
// without materials is drawn plainly (one primitive) as before. A library that cannot be read,
// or a name no library defines, is left out with a note.
Status attach_obj_materials(Mesh& m, const std::string& name, const std::filesystem::path& dir,
                            const std::vector<std::string>& libraries, const std::vector<std::string>& used,
                            std::vector<int32_t> face_material, std::vector<std::string>* notes) {
  auto note = [&](const std::string& s) {
    if (notes) notes->push_back(s);
  };
  std::map<std::string, Material> defined;  // name -> material (its images re-indexed into m.images)
  bool any_library = false;
  for (const std::string& lib_name : libraries) {
    std::string file = lib_name;
    std::replace(file.begin(), file.end(), '\\', '/');
    Result<MtlLibrary> lib = read_mtl(dir / file, notes);
    if (!lib.ok()) {
      note(name + ": material library '" + lib_name + "' is left out: " + lib.status().message());
      continue;
    }
    any_library = true;
    const auto offset = static_cast<int32_t>(m.images.size());
    for (TextureImage& img : lib->images) m.images.push_back(std::move(img));
    for (Material& mat : lib->materials) {
      for (TextureSlot* slot : mat.slots())
        if (slot->image >= 0) slot->image += offset;
      std::string key = mat.name;  // before the move: argument order is unspecified
      defined.emplace(std::move(key), std::move(mat));
    }
  }
  if (!any_library) {
    if (libraries.empty())
      note(name + ": its " + std::to_string(used.size()) + " usemtl material(s) are left out: the file names no material library (mtllib)");
    m.images.clear();
    return ok_status();
  }
  std::string undefined;
  for (const std::string& u : used) {
    auto it = defined.find(u);
    Material mat;
    if (it != defined.end()) {
      mat = it->second;
    } else {
      mat.name = u;
      mat.metallic = 0.0f;
      undefined += (undefined.empty() ? "" : ", ") + u;
    }
    m.materials.push_back(std::move(mat));
  }
  if (!undefined.empty()) note(name + ": no material library defines " + undefined + ": drawn in plain white");
  // Images no used material refers to are dropped (a library shared by many models).
  std::vector<int32_t> keep(m.images.size(), -1);
  std::vector<TextureImage> images;
  for (Material& mat : m.materials)
    for (TextureSlot* slot : mat.slots())
      if (slot->image >= 0) {
        int32_t& k = keep[static_cast<size_t>(slot->image)];
        if (k < 0) {
          k = static_cast<int32_t>(images.size());
          images.push_back(m.images[static_cast<size_t>(slot->image)]);
        }
        slot->image = k;
      }
  m.images = std::move(images);
  m.face_material = std::move(face_material);
  return ok_status();
}

}  // namespace

Result<Mesh> parse_obj(std::string_view text, const std::string& name, const std::filesystem::path& material_dir,
                       std::vector<std::string>* notes) {
  LineReader lr(text, name);
  // Flat arrays, copied into Eigen at the end: push_back on a vector is the fastest append.
  std::vector<float> pos, col, uv;
  pos.reserve(text.size() / 24);
  int64_t num_colored = 0, num_normals = 0;
  std::vector<int32_t> tri, tri_uv, face_polygon, polygon_sizes;
  bool all_corners_have_uv = true;
  std::vector<ForwardRef> fwd_v, fwd_vt, fwd_vn;
  std::vector<Corner> corners;
  std::vector<int32_t> cv, cvt;

  std::vector<VertexGroup> groups;
  std::map<std::string, int> group_index;
  int current_group = -1;

  std::vector<std::string> libraries, material_names;  // mtllib files; usemtl names in first-use order
  std::vector<int32_t> face_material;                   // per triangle, into material_names (-1: none)
  std::map<std::string, int32_t> material_index;
  int32_t current_material = -1;
  auto rest_of_line = [](const char* b, const char* e) {
    b = skip_blanks(b, e);
    while (e > b && is_blank(e[-1])) --e;
    return std::string(b, e);
  };

  const char* b;
  const char* e;
  while (lr.next(b, e)) {
    const char* p = skip_blanks(b, e);
    if (p == e || *p == '#') continue;
    const char* ke = token_end(p, e);
    const size_t klen = static_cast<size_t>(ke - p);
    if (klen == 1 && *p == 'v') {
      float x[7];
      int n = 0;
      FX_RETURN_IF_ERROR(parse_floats(lr, ke, e, "vertex coordinate", x, 7, n));
      if (n < 3) return lr.fail("vertex has " + std::to_string(n) + " coordinate(s), expected x y z");
      if (n == 5) return lr.fail("vertex has 5 values, expected x y z [w] or x y z r g b");
      pos.insert(pos.end(), x, x + 3);
      if (n >= 6) {
        // Colours are rare, so they are stored for the vertices that have one, in order; they
        // are kept only if that turns out to be every vertex.
        if (num_colored == static_cast<int64_t>(pos.size() / 3) - 1) col.insert(col.end(), x + 3, x + 6);
        ++num_colored;
      }
    } else if (klen == 2 && p[0] == 'v' && p[1] == 't') {
      float x[3] = {0, 0, 0};
      int n = 0;
      FX_RETURN_IF_ERROR(parse_floats(lr, ke, e, "texture coordinate", x, 3, n));
      if (n < 1) return lr.fail("texture coordinate line has no values");
      uv.push_back(x[0]);
      uv.push_back(x[1]);
    } else if (klen == 2 && p[0] == 'v' && p[1] == 'n') {
      float x[3];
      int n = 0;
      FX_RETURN_IF_ERROR(parse_floats(lr, ke, e, "normal", x, 3, n));
      if (n < 3) return lr.fail("normal has " + std::to_string(n) + " value(s), expected x y z");
      ++num_normals;
    } else if (klen == 1 && *p == 'f') {
      cv.clear();
      cvt.clear();
      bool face_has_uv = true;
      const int64_t nv = static_cast<int64_t>(pos.size() / 3), nt = static_cast<int64_t>(uv.size() / 2);
      for (p = skip_blanks(ke, e); p < e && *p != '#'; p = skip_blanks(p, e)) {
        const char* te = token_end(p, e);
        Corner c;
        FX_RETURN_IF_ERROR(parse_corner(lr, p, te, c));
        int32_t v = 0, t = -1, unused = 0;
        FX_RETURN_IF_ERROR(resolve_index(lr, c.v, nv, "vertex", p, te, fwd_v, v));
        if (c.has_vt) FX_RETURN_IF_ERROR(resolve_index(lr, c.vt, nt, "texture coordinate", p, te, fwd_vt, t));
        if (c.has_vn) FX_RETURN_IF_ERROR(resolve_index(lr, c.vn, num_normals, "normal", p, te, fwd_vn, unused));
        if (t < 0) face_has_uv = false;
        cv.push_back(v);
        cvt.push_back(t);
        p = te;
      }
      if (cv.size() < 3)
        return lr.fail("face has " + std::to_string(cv.size()) + " corner(s), a face needs at least 3");
      if (!face_has_uv) all_corners_have_uv = false;
      const auto poly = static_cast<int32_t>(polygon_sizes.size());
      polygon_sizes.push_back(static_cast<int32_t>(cv.size()));
      for (size_t k = 1; k + 1 < cv.size(); ++k) {
        tri.insert(tri.end(), {cv[0], cv[k], cv[k + 1]});
        if (all_corners_have_uv) tri_uv.insert(tri_uv.end(), {cvt[0], cvt[k], cvt[k + 1]});
        face_polygon.push_back(poly);
        face_material.push_back(current_material);
      }
      if (current_group >= 0) {
        auto& gv = groups[static_cast<size_t>(current_group)].vertices;
        gv.insert(gv.end(), cv.begin(), cv.end());
      }
    } else if (klen == 1 && (*p == 'g' || *p == 'o')) {
      const char* nb = skip_blanks(ke, e);
      const char* ne = e;
      while (ne > nb && is_blank(ne[-1])) --ne;
      std::string gname(nb, ne);
      if (gname.empty()) gname = "default";
      auto [it, inserted] = group_index.emplace(gname, static_cast<int>(groups.size()));
      if (inserted) groups.push_back({gname, {}});
      current_group = it->second;
    } else if (klen == 6 && std::memcmp(p, "usemtl", 6) == 0) {
      const std::string mname = rest_of_line(ke, e);
      auto [it, inserted] = material_index.emplace(mname, static_cast<int32_t>(material_names.size()));
      if (inserted) material_names.push_back(mname);
      current_material = it->second;
    } else if (klen == 6 && std::memcmp(p, "mtllib", 6) == 0) {
      if (std::string lib = rest_of_line(ke, e); !lib.empty()) libraries.push_back(std::move(lib));
    }
    // Anything else (s, l, p, vp, curves...) says nothing about the geometry we keep.
  }

  const int64_t nv = static_cast<int64_t>(pos.size() / 3);
  if (nv == 0) return error(name + ": empty mesh: no vertex ('v') lines in " + std::to_string(lr.line()) + " lines");
  if (nv > std::numeric_limits<int32_t>::max()) return error(name + ": too many vertices");
  FX_RETURN_IF_ERROR(check_forward(lr, fwd_v, nv, "vertex", "vertices"));
  FX_RETURN_IF_ERROR(check_forward(lr, fwd_vt, static_cast<int64_t>(uv.size() / 2), "texture coordinate", "texture coordinates"));
  FX_RETURN_IF_ERROR(check_forward(lr, fwd_vn, num_normals, "normal", "normals"));

  Mesh m;
  m.V = Eigen::Map<const MatrixX3f>(pos.data(), nv, 3);
  const auto nf = static_cast<Eigen::Index>(tri.size() / 3);
  m.F = Eigen::Map<const MatrixX3i>(tri.data(), nf, 3);
  m.face_polygon = std::move(face_polygon);
  m.polygon_sizes = std::move(polygon_sizes);
  if (all_corners_have_uv && nf > 0 && !uv.empty()) {
    m.UV = Eigen::Map<const MatrixX2f>(uv.data(), static_cast<Eigen::Index>(uv.size() / 2), 2);
    m.FUV = Eigen::Map<const MatrixX3i>(tri_uv.data(), nf, 3);
  }
  if (num_colored == nv) m.C = Eigen::Map<const MatrixX3f>(col.data(), nv, 3);
  for (auto& g : groups) {
    if (g.vertices.empty()) continue;
    std::sort(g.vertices.begin(), g.vertices.end());
    g.vertices.erase(std::unique(g.vertices.begin(), g.vertices.end()), g.vertices.end());
    m.groups.push_back(std::move(g));
  }
  if (!material_names.empty() && !material_dir.empty())
    FX_RETURN_IF_ERROR(attach_obj_materials(m, name, material_dir, libraries, material_names, std::move(face_material), notes));
  return m;
}

Result<Mesh> read_obj(const std::filesystem::path& path, std::vector<std::string>* notes) {
  FX_ASSIGN_OR_RETURN(std::string text, read_file(path));
  return parse_obj(text, path.string(), path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path(),
                   notes);
}

Result<MatrixX3f> parse_obj_positions(std::string_view text, const std::string& name) {
  LineReader lr(text, name);
  std::vector<float> pos;
  pos.reserve(text.size() / 24);
  const char* b;
  const char* e;
  while (lr.next(b, e)) {
    const char* p = skip_blanks(b, e);
    // Only "v" lines: one character compare rejects faces, UVs and normals without tokenising.
    if (e - p < 2 || p[0] != 'v' || !is_blank(p[1])) continue;
    float x[7];
    int n = 0;
    FX_RETURN_IF_ERROR(parse_floats(lr, p + 1, e, "vertex coordinate", x, 7, n));
    if (n < 3) return lr.fail("vertex has " + std::to_string(n) + " coordinate(s), expected x y z");
    pos.insert(pos.end(), x, x + 3);
  }
  const int64_t nv = static_cast<int64_t>(pos.size() / 3);
  if (nv == 0) return error(name + ": empty mesh: no vertex ('v') lines in " + std::to_string(lr.line()) + " lines");
  return MatrixX3f(Eigen::Map<const MatrixX3f>(pos.data(), nv, 3));
}

Result<MatrixX3f> read_obj_positions(const std::filesystem::path& path) {
  FX_ASSIGN_OR_RETURN(std::string text, read_file(path));
  return parse_obj_positions(text, path.string());
}

namespace {

void append_float(std::string& out, float x) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, x);  // shortest text that reads back exactly
  out.append(buf, r.ptr);
}

void append_int(std::string& out, int64_t x) {
  char buf[24];
  auto r = std::to_chars(buf, buf + sizeof buf, x);
  out.append(buf, r.ptr);
}

// True when triangles [t0, t0 + n - 2) are exactly the fan split of one n-gon in `I` (F or FUV):
// triangle k is (c0, c_{k+1}, c_{k+2}).
bool is_fan(const MatrixX3i& I, Eigen::Index t0, int n) {
  for (int k = 1; k < n - 2; ++k) {
    if (I(t0 + k, 0) != I(t0, 0) || I(t0 + k, 1) != I(t0 + k - 1, 2)) return false;
  }
  return true;
}

}  // namespace

std::string format_obj(const Mesh& m, const std::string& material_library) {
  std::string out;
  out.reserve(static_cast<size_t>(m.V.rows() * 40 + m.F.rows() * 30));
  out += "# written by facexfer: ";
  append_int(out, m.V.rows());
  out += " vertices\n";
  const bool materials = !material_library.empty() && m.has_materials();
  if (materials) out += "mtllib " + material_library + "\n";
  int32_t current = -2;  // the material of the last face written
  auto use_material = [&](Eigen::Index t) {
    if (!materials || m.face_material[size_t(t)] == current) return;
    current = m.face_material[size_t(t)];
    out += "usemtl " + (current >= 0 ? m.materials[size_t(current)].name : std::string("none")) + "\n";
  };
  const bool colors = m.has_colors(), uvs = m.has_uv();
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    out += 'v';
    for (int c = 0; c < 3; ++c) out += ' ', append_float(out, m.V(i, c));
    if (colors)
      for (int c = 0; c < 3; ++c) out += ' ', append_float(out, m.C(i, c));
    out += '\n';
  }
  if (uvs)
    for (Eigen::Index i = 0; i < m.UV.rows(); ++i) {
      out += "vt ";
      append_float(out, m.UV(i, 0));
      out += ' ';
      append_float(out, m.UV(i, 1));
      out += '\n';
    }

  auto corner = [&](Eigen::Index t, int c) {
    out += ' ';
    append_int(out, int64_t{m.F(t, c)} + 1);
    if (uvs) {
      out += '/';
      append_int(out, int64_t{m.FUV(t, c)} + 1);
    }
  };
  auto write_triangle = [&](Eigen::Index t) {
    use_material(t);
    out += 'f';
    for (int c = 0; c < 3; ++c) corner(t, c);
    out += '\n';
  };

  // The polygon record is trusted only if it covers the triangles exactly; a mesh edited since
  // it was read (or made in code) is written as triangles.
  int64_t covered = 0;
  for (int32_t s : m.polygon_sizes) covered += s >= 3 ? s - 2 : 1 << 30;
  const bool polygons_ok = static_cast<int64_t>(m.face_polygon.size()) == m.F.rows() && covered == m.F.rows();
  if (!polygons_ok) {
    for (Eigen::Index t = 0; t < m.F.rows(); ++t) write_triangle(t);
    return out;
  }
  Eigen::Index t = 0;
  for (size_t p = 0; p < m.polygon_sizes.size(); ++p) {
    const int n = m.polygon_sizes[p];
    bool fan = true;
    for (int k = 0; k < n - 2; ++k) fan = fan && m.face_polygon[static_cast<size_t>(t + k)] == static_cast<int32_t>(p);
    fan = fan && is_fan(m.F, t, n) && (!uvs || is_fan(m.FUV, t, n));
    if (!fan) {
      for (int k = 0; k < n - 2; ++k) write_triangle(t + k);
    } else {
      use_material(t);
      out += 'f';
      corner(t, 0);
      corner(t, 1);
      for (int k = 0; k < n - 2; ++k) corner(t + k, 2);
      out += '\n';
    }
    t += n - 2;
  }
  return out;
}

Result<std::string> write_obj_materials(const Mesh& m, const std::filesystem::path& folder, const std::string& stem) {
  // Image files: the name each came with when it is a plain file name of its type, else stem_N.
  std::vector<std::string> files;
  std::set<std::string> used;
  for (size_t k = 0; k < m.images.size(); ++k) {
    const TextureImage& img = m.images[k];
    const std::string ext = img.mime_type == "image/jpeg" ? ".jpg" : ".png";
    std::string name = std::filesystem::path(img.name).filename().string();
    const std::string have = lower_extension(name);
    const bool fits = ext == ".png" ? have == ".png" : (have == ".jpg" || have == ".jpeg");
    const bool plain = !name.empty() && name.find_first_of(" \t\\/") == std::string::npos && name[0] != '-';
    if (!fits || !plain || used.count(name)) name = stem + "_" + std::to_string(k) + ext;
    for (int n = 2; used.count(name); ++n) name = stem + "_" + std::to_string(k) + "_" + std::to_string(n) + ext;
    used.insert(name);
    files.push_back(name);
    FX_RETURN_IF_ERROR(write_file_atomically(folder / name, img.bytes));
  }
  std::string mtl = "# written by facexfer: " + std::to_string(m.materials.size()) + " materials\n";
  auto number = [](double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", x);
    return std::string(buf);
  };
  auto map = [&](const char* key, const TextureSlot& slot, bool with_scale) {
    if (slot.image < 0) return;
    mtl += std::string(key) + (with_scale && slot.scale != 1.0f ? " -bm " + number(slot.scale) : "") + " " +
           files[size_t(slot.image)] + "\n";
  };
  std::vector<Material> all = m.materials;
  if (std::find(m.face_material.begin(), m.face_material.end(), -1) != m.face_material.end()) {
    all.push_back(Material{});
    all.back().name = "none";
    all.back().metallic = 0.0f;
  }
  for (const Material& mat : all) {
    mtl += "\nnewmtl " + mat.name + "\n";
    mtl += "Kd " + number(mat.base_color[0]) + " " + number(mat.base_color[1]) + " " + number(mat.base_color[2]) + "\n";
    if (mat.base_color[3] < 1.0f) mtl += "d " + number(mat.base_color[3]) + "\n";
    const double shine = (1.0 - std::clamp(double(mat.roughness), 0.0, 1.0));
    mtl += "Ns " + number(1000.0 * shine * shine) + "\n";  // roughness = 1 - sqrt(Ns / 1000), as read
    if (mat.metallic > 0.0f) mtl += "Pm " + number(mat.metallic) + "\n";
    if (mat.emissive != std::array<float, 3>{0, 0, 0})
      mtl += "Ke " + number(mat.emissive[0]) + " " + number(mat.emissive[1]) + " " + number(mat.emissive[2]) + "\n";
    map("map_Kd", mat.base_color_texture, false);
    map("map_Ke", mat.emissive_texture, false);
    map("map_Bump", mat.normal_texture, true);
  }
  const std::string library = stem + ".mtl";
  FX_RETURN_IF_ERROR(write_file_atomically(folder / library, mtl));
  return library;
}

Status write_obj(const Mesh& mesh, const std::filesystem::path& path) {
  FX_RETURN_IF_ERROR(validate_mesh(mesh, path.string()));
  std::string library;
  if (mesh.has_materials()) {
    const std::filesystem::path folder = path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
    FX_ASSIGN_OR_RETURN(library, write_obj_materials(mesh, folder, path.stem().string()));
  }
  return write_file_atomically(path, format_obj(mesh, library));
}

}  // namespace facexfer::io
