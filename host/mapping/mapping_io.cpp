#include "host/mapping/mapping_io.h"

#include <cstring>
#include <string>

#include "host/core/file_util.h"

namespace facexfer::mapping {

namespace {

constexpr char kMagic[8] = {'F', 'X', 'M', 'A', 'P', '\n', 0x1a, 0};

uint64_t fnv1a(const void* data, size_t bytes, uint64_t h = 1469598103934665603ull) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < bytes; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}

class Writer {
 public:
  template <typename T>
  void put(const T& v) {
    raw(&v, sizeof(T));
  }
  template <typename T>
  void put_array(const T* p, size_t n) {
    raw(p, n * sizeof(T));
  }
  void raw(const void* p, size_t n) { bytes_.append(static_cast<const char*>(p), n); }
  std::string& bytes() { return bytes_; }

 private:
  std::string bytes_;
};

class Reader {
 public:
  Reader(const std::string& bytes, size_t end) : bytes_(bytes), end_(end) {}
  template <typename T>
  bool get(T* v) {
    return raw(v, sizeof(T));
  }
  template <typename T>
  bool get_array(T* p, size_t n) {
    return raw(p, n * sizeof(T));
  }
  bool raw(void* p, size_t n) {
    if (n > end_ - pos_) return false;
    std::memcpy(p, bytes_.data() + pos_, n);
    pos_ += n;
    return true;
  }
  size_t pos() const { return pos_; }

 private:
  const std::string& bytes_;
  size_t end_;
  size_t pos_ = 0;
};

Status check_sizes(const Mapping& m) {
  const auto n = static_cast<size_t>(m.num_target_vertices);
  if (m.region.size() != n || m.source_triangle.size() != n || static_cast<size_t>(m.bary.rows()) != n ||
      m.offset.size() != n)
    return error("mapping: per-vertex arrays do not have num_target_vertices (" + std::to_string(n) + ") entries");
  if (m.landmark_target_vertex.size() != m.landmark_index.size())
    return error("mapping: landmark_target_vertex and landmark_index differ in length");
  if (!m.source_landmarks.empty() && m.source_landmarks.points.size() != static_cast<size_t>(kNumLandmarks))
    return error("mapping: source landmarks are neither empty nor 68");
  return ok_status();
}

}  // namespace

uint64_t topology_hash(const Mesh& mesh) {
  const int64_t nv = mesh.num_vertices();
  uint64_t h = fnv1a(&nv, sizeof(nv));
  return fnv1a(mesh.F.data(), static_cast<size_t>(mesh.F.size()) * sizeof(int32_t), h);
}

Status write_mapping(const Mapping& m, const std::filesystem::path& path) {
  FX_RETURN_IF_ERROR(check_sizes(m).with_context("writing " + path.string()));
  Writer w;
  w.raw(kMagic, sizeof(kMagic));
  w.put(kMappingFileVersion);
  w.put(static_cast<uint32_t>(m.region_maps.size()));
  w.put(m.num_source_vertices);
  w.put(m.num_source_triangles);
  w.put(m.num_target_vertices);
  w.put(m.source_topology_hash);
  w.put(m.target_topology_hash);
  w.put(static_cast<uint32_t>(m.landmark_target_vertex.size()));
  w.put(static_cast<uint32_t>(m.source_landmarks.points.size()));
  const auto n = static_cast<size_t>(m.num_target_vertices);
  w.put_array(m.region.data(), n);
  w.put_array(m.source_triangle.data(), n);
  w.put_array(m.bary.data(), n * 3);
  w.put_array(m.offset.data(), n);
  for (const Eigen::Matrix3f& a : m.region_maps)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) w.put(a(i, j));
  w.put_array(m.landmark_target_vertex.data(), m.landmark_target_vertex.size());
  w.put_array(m.landmark_index.data(), m.landmark_index.size());
  for (const SurfacePoint& p : m.source_landmarks.points) {
    w.put(p.vertex);
    w.put(p.triangle);
    w.put_array(p.bary.data(), 3);
  }
  const uint64_t h = fnv1a(w.bytes().data(), w.bytes().size());
  w.put(h);
  return io::write_file_atomically(path, w.bytes());
}

Result<Mapping> read_mapping(const std::filesystem::path& path) {
  FX_ASSIGN_OR_RETURN(std::string bytes, io::read_file(path));
  const std::string name = path.string();
  auto fail = [&](const std::string& what) { return error(name + ": " + what); };
  if (bytes.size() < sizeof(kMagic) + sizeof(uint64_t) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0)
    return fail("not a facexfer mapping file (bad magic)");
  const size_t body = bytes.size() - sizeof(uint64_t);
  uint64_t stored = 0;
  std::memcpy(&stored, bytes.data() + body, sizeof(stored));
  Reader r(bytes, body);
  char magic[8];
  r.raw(magic, sizeof(magic));
  uint32_t version = 0, regions = 0, nl = 0, ns = 0;
  Mapping m;
  if (!r.get(&version)) return fail("truncated header");
  if (version != kMappingFileVersion)
    return fail("mapping file version " + std::to_string(version) + ", this program reads version " +
                std::to_string(kMappingFileVersion));
  if (fnv1a(bytes.data(), body) != stored) return fail("checksum mismatch (truncated or damaged file)");
  if (!r.get(&regions) || !r.get(&m.num_source_vertices) || !r.get(&m.num_source_triangles) ||
      !r.get(&m.num_target_vertices) || !r.get(&m.source_topology_hash) || !r.get(&m.target_topology_hash) ||
      !r.get(&nl) || !r.get(&ns))
    return fail("truncated header");
  if (m.num_target_vertices < 0 || m.num_source_vertices < 0 || m.num_source_triangles < 0 ||
      static_cast<uint64_t>(m.num_target_vertices) > body || (ns != 0 && ns != kNumLandmarks))
    return fail("corrupt header");
  const auto n = static_cast<size_t>(m.num_target_vertices);
  m.region.resize(n);
  m.source_triangle.resize(n);
  m.bary.resize(static_cast<Eigen::Index>(n), 3);
  m.offset.resize(n);
  bool ok = r.get_array(m.region.data(), n) && r.get_array(m.source_triangle.data(), n) &&
            r.get_array(m.bary.data(), n * 3) && r.get_array(m.offset.data(), n);
  m.region_maps.resize(regions);
  for (Eigen::Matrix3f& a : m.region_maps)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) ok = ok && r.get(&a(i, j));
  m.landmark_target_vertex.resize(nl);
  m.landmark_index.resize(nl);
  ok = ok && r.get_array(m.landmark_target_vertex.data(), nl) && r.get_array(m.landmark_index.data(), nl);
  m.source_landmarks.points.resize(ns);
  for (SurfacePoint& p : m.source_landmarks.points)
    ok = ok && r.get(&p.vertex) && r.get(&p.triangle) && r.get_array(p.bary.data(), 3);
  if (!ok) return fail("truncated");
  if (r.pos() != body) return fail("trailing bytes after the mapping");
  for (size_t i = 0; i < n; ++i) {
    if (m.region[i] < 0 || m.region[i] >= static_cast<int32_t>(regions))
      return fail("vertex " + std::to_string(i) + ": region out of range");
    if (m.source_triangle[i] < -1 || m.source_triangle[i] >= m.num_source_triangles)
      return fail("vertex " + std::to_string(i) + ": source triangle out of range");
  }
  for (size_t i = 0; i < nl; ++i)
    if (m.landmark_target_vertex[i] < 0 || m.landmark_target_vertex[i] >= m.num_target_vertices ||
        m.landmark_index[i] < 0 || m.landmark_index[i] >= kNumLandmarks)
      return fail("landmark entry " + std::to_string(i) + " out of range");
  return m;
}

Status check_mapping_matches(const Mapping& m, const Mesh& source, const Mesh& target) {
  if (m.num_source_vertices != source.num_vertices() || m.num_source_triangles != source.num_faces())
    return error("the mapping was built for a source of " + std::to_string(m.num_source_vertices) + " vertices / " +
                 std::to_string(m.num_source_triangles) + " triangles, this source has " +
                 std::to_string(source.num_vertices()) + " / " + std::to_string(source.num_faces()));
  if (m.num_target_vertices != target.num_vertices())
    return error("the mapping was built for a target of " + std::to_string(m.num_target_vertices) +
                 " vertices, this target has " + std::to_string(target.num_vertices()));
  if (m.source_topology_hash != topology_hash(source)) return error("the source's triangles differ from the mapping's");
  if (m.target_topology_hash != topology_hash(target)) return error("the target's triangles differ from the mapping's");
  return ok_status();
}

}  // namespace facexfer::mapping
