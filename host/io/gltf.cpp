#include "host/io/gltf.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <set>
#include <sstream>

#include "cpu_reference/vertex_normals.h"
#include "host/core/file_util.h"
#include "host/io/internal/json_landmarks.h"
#include "host/io/texture.h"

namespace facexfer::io {

namespace {

constexpr const char* kVertexAttribute = "_FACEXFER_VERTEX";

// ---------------------------------------------------------------------------------------------
// Writing

// Unit normals for glTF: the CPU reference's area-weighted normals, with +Z where a vertex has
// no area around it (isolated, or only degenerate triangles), because glTF requires unit length.
MatrixX3f unit_vertex_normals(const MatrixX3f& V, const MatrixX3i& F) {
  MatrixX3f N = ref::vertex_normals(V, F);
  for (Eigen::Index i = 0; i < N.rows(); ++i) {
    const float len = N.row(i).norm();
    if (!(len > 0.5f && len < 1.5f)) N.row(i) = Eigen::RowVector3f(0, 0, 1);
  }
  return N;
}

// glTF has one UV per vertex, OBJ one per corner: a vertex whose corners use different UVs (a
// seam) becomes one glTF vertex per distinct UV. The first UV seen keeps the vertex's own index,
// the others are appended after #V, so indices below #V mean the same in both worlds.
struct GltfVertices {
  std::vector<int32_t> source;  // glTF vertex -> mesh vertex (#V + seam copies)
  MatrixX3i F;                  // triangles over glTF vertices
  std::vector<float> uv;        // 2 per glTF vertex in glTF convention (v down), if the mesh has UVs
};

GltfVertices split_uv_seams(const Mesh& m) {
  GltfVertices g;
  const auto nv = static_cast<int32_t>(m.V.rows());
  g.source.resize(static_cast<size_t>(nv));
  std::iota(g.source.begin(), g.source.end(), 0);
  g.F = m.F;
  if (!m.has_uv()) return g;
  g.uv.assign(static_cast<size_t>(nv) * 2, 0.0f);
  struct Entry {
    float u, v;
    int32_t gltf_vertex, next;
  };
  std::vector<int32_t> head(static_cast<size_t>(nv), -1);  // per vertex, a list of its distinct UVs
  std::vector<Entry> entries;
  entries.reserve(static_cast<size_t>(nv) + static_cast<size_t>(nv) / 8);
  for (Eigen::Index t = 0; t < m.F.rows(); ++t)
    for (int c = 0; c < 3; ++c) {
      const int32_t v = m.F(t, c);
      const float u = m.UV(m.FUV(t, c), 0), w = 1.0f - m.UV(m.FUV(t, c), 1);
      int32_t found = -1;
      for (int32_t k = head[static_cast<size_t>(v)]; k >= 0; k = entries[static_cast<size_t>(k)].next)
        if (entries[static_cast<size_t>(k)].u == u && entries[static_cast<size_t>(k)].v == w) {
          found = entries[static_cast<size_t>(k)].gltf_vertex;
          break;
        }
      if (found < 0) {
        if (head[static_cast<size_t>(v)] < 0) {
          found = v;
          g.uv[2 * static_cast<size_t>(v)] = u;
          g.uv[2 * static_cast<size_t>(v) + 1] = w;
        } else {
          found = static_cast<int32_t>(g.source.size());
          g.source.push_back(v);
          g.uv.push_back(u);
          g.uv.push_back(w);
        }
        entries.push_back({u, w, found, head[static_cast<size_t>(v)]});
        head[static_cast<size_t>(v)] = static_cast<int32_t>(entries.size() - 1);
      }
      g.F(t, c) = found;
    }
  return g;
}

class ModelBuilder {
 public:
  explicit ModelBuilder(tinygltf::Model& m) : m_(m) { m_.buffers.resize(1); }

  int view(const void* data, size_t bytes, int target) { return append_gltf_buffer_view(m_, data, bytes, target); }

  int accessor(int view, int component_type, int type, size_t count, std::vector<double> min = {},
               std::vector<double> max = {}) {
    tinygltf::Accessor a;
    a.bufferView = view;
    a.componentType = component_type;
    a.type = type;
    a.count = count;
    a.minValues = std::move(min);
    a.maxValues = std::move(max);
    m_.accessors.push_back(std::move(a));
    return static_cast<int>(m_.accessors.size() - 1);
  }

  tinygltf::Accessor& get(int accessor) { return m_.accessors[static_cast<size_t>(accessor)]; }

 private:
  tinygltf::Model& m_;
};

void min_max3(const std::vector<float>& xyz, std::vector<double>& mn, std::vector<double>& mx);

// A morph target's POSITION deltas `d` (#ng x 3 floats) as an accessor: sparse (only the moving
// vertices) when that is smaller and allowed, else dense; min/max over all #ng values. Returns
// the accessor; *sparse tells which.
int add_target_accessor(ModelBuilder& b, const std::vector<float>& d, size_t ng, bool allow_sparse, bool* sparse) {
  std::vector<uint32_t> moving;
  for (size_t i = 0; i < ng; ++i)
    if (d[3 * i] != 0.0f || d[3 * i + 1] != 0.0f || d[3 * i + 2] != 0.0f) moving.push_back(static_cast<uint32_t>(i));
  std::vector<double> mn, mx;
  min_max3(d, mn, mx);  // over all #V values, zeros of a sparse accessor included
  // glTF needs at least one sparse entry; an all-zero target lists vertex 0 with a zero delta.
  if (moving.empty()) moving.push_back(0);
  const size_t index_bytes = ng <= 256 ? 1 : ng <= 65536 ? 2 : 4;
  const size_t sparse_bytes = (moving.size() * index_bytes + 3) / 4 * 4 + moving.size() * 12;
  const size_t dense_bytes = ng * 12;
  *sparse = allow_sparse && sparse_bytes < dense_bytes;
  if (!*sparse)
    return b.accessor(b.view(d.data(), d.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER), TINYGLTF_COMPONENT_TYPE_FLOAT,
                      TINYGLTF_TYPE_VEC3, ng, mn, mx);
  std::vector<unsigned char> idx(moving.size() * index_bytes);
  std::vector<float> val(moving.size() * 3);
  for (size_t j = 0; j < moving.size(); ++j) {
    const uint32_t i = moving[j];
    if (index_bytes == 1) idx[j] = static_cast<unsigned char>(i);
    if (index_bytes == 2) {
      const auto x = static_cast<uint16_t>(i);
      std::memcpy(&idx[2 * j], &x, 2);
    }
    if (index_bytes == 4) std::memcpy(&idx[4 * j], &i, 4);
    for (int c = 0; c < 3; ++c) val[3 * j + static_cast<size_t>(c)] = d[3 * i + static_cast<size_t>(c)];
  }
  const int iv = b.view(idx.data(), idx.size(), 0);  // sparse views have no target
  const int vv = b.view(val.data(), val.size() * 4, 0);
  const int acc = b.accessor(-1, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, ng, mn, mx);
  tinygltf::Accessor* a = &b.get(acc);
  a->sparse.isSparse = true;
  a->sparse.count = static_cast<int>(moving.size());
  a->sparse.indices.bufferView = iv;
  a->sparse.indices.byteOffset = 0;
  a->sparse.indices.componentType = index_bytes == 1   ? TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE
                                    : index_bytes == 2 ? TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT
                                                       : TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
  a->sparse.values.bufferView = vv;
  a->sparse.values.byteOffset = 0;
  return acc;
}

void min_max3(const std::vector<float>& xyz, std::vector<double>& mn, std::vector<double>& mx) {
  mn.assign(3, std::numeric_limits<double>::infinity());
  mx.assign(3, -std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < xyz.size(); ++i) {
    mn[i % 3] = std::min(mn[i % 3], double{xyz[i]});
    mx[i % 3] = std::max(mx[i % 3], double{xyz[i]});
  }
}

tinygltf::Value to_value(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::boolean:
      return tinygltf::Value(j.get<bool>());
    case nlohmann::json::value_t::number_integer:
    case nlohmann::json::value_t::number_unsigned: {
      const int64_t x = j.get<int64_t>();
      if (x >= std::numeric_limits<int>::min() && x <= std::numeric_limits<int>::max())
        return tinygltf::Value(static_cast<int>(x));
      return tinygltf::Value(static_cast<double>(x));
    }
    case nlohmann::json::value_t::number_float:
      return tinygltf::Value(j.get<double>());
    case nlohmann::json::value_t::string:
      return tinygltf::Value(j.get<std::string>());
    case nlohmann::json::value_t::array: {
      tinygltf::Value::Array a;
      a.reserve(j.size());
      for (const auto& e : j) a.push_back(to_value(e));
      return tinygltf::Value(std::move(a));
    }
    case nlohmann::json::value_t::object: {
      tinygltf::Value::Object o;
      for (const auto& [k, v] : j.items()) o.emplace(k, to_value(v));
      return tinygltf::Value(std::move(o));
    }
    default:
      return tinygltf::Value();
  }
}

nlohmann::json from_value(const tinygltf::Value& v) {
  switch (v.Type()) {
    case tinygltf::BOOL_TYPE:
      return v.Get<bool>();
    case tinygltf::INT_TYPE:
      return v.Get<int>();
    case tinygltf::REAL_TYPE:
      return v.Get<double>();
    case tinygltf::STRING_TYPE:
      return v.Get<std::string>();
    case tinygltf::ARRAY_TYPE: {
      nlohmann::json a = nlohmann::json::array();
      for (size_t i = 0; i < v.ArrayLen(); ++i) a.push_back(from_value(v.Get(static_cast<int>(i))));
      return a;
    }
    case tinygltf::OBJECT_TYPE: {
      nlohmann::json o = nlohmann::json::object();
      for (const auto& k : v.Keys()) o[k] = from_value(v.Get(k));
      return o;
    }
    default:
      return nullptr;
  }
}

// Run-length polygon sizes [size, count, size, count, ...]; empty for an all-triangle mesh.
nlohmann::json polygon_runs(const Mesh& m) {
  nlohmann::json runs = nlohmann::json::array();
  int64_t covered = 0;
  for (int32_t s : m.polygon_sizes) covered += s - 2;
  const bool consistent = static_cast<int64_t>(m.face_polygon.size()) == m.F.rows() && covered == m.F.rows();
  if (!consistent || std::all_of(m.polygon_sizes.begin(), m.polygon_sizes.end(), [](int32_t s) { return s == 3; }))
    return runs;
  for (size_t p = 0; p < m.polygon_sizes.size();) {
    size_t q = p;
    while (q < m.polygon_sizes.size() && m.polygon_sizes[q] == m.polygon_sizes[p]) ++q;
    runs.push_back(m.polygon_sizes[p]);
    runs.push_back(q - p);
    p = q;
  }
  return runs;
}

// The triangles grouped by material for one primitive each, in the order the materials first
// appear, each group in its own order (a stable sort): a mesh whose materials are already in
// runs, as OBJ usemtl blocks and glTF primitives read, keeps its triangle order. `order[t]` is
// the mesh triangle that goes t-th; `runs` the (material, first, count) of each primitive.
struct MaterialRun {
  int32_t material;
  size_t first, count;
};
void material_order(const Mesh& m, std::vector<int32_t>& order, std::vector<MaterialRun>& runs) {
  const size_t nf = static_cast<size_t>(m.F.rows());
  order.resize(nf);
  std::iota(order.begin(), order.end(), 0);
  runs.clear();
  if (!m.has_materials() || nf == 0) {
    runs.push_back({-1, 0, nf});
    return;
  }
  std::map<int32_t, size_t> rank;  // material -> its place by first appearance
  std::vector<size_t> key(nf);     // per triangle, its material's place
  for (size_t t = 0; t < nf; ++t) key[t] = rank.emplace(m.face_material[t], rank.size()).first->second;
  std::stable_sort(order.begin(), order.end(), [&](int32_t a, int32_t b) { return key[size_t(a)] < key[size_t(b)]; });
  for (size_t t = 0; t < nf;) {
    const int32_t mat = m.face_material[size_t(order[t])];
    size_t u = t;
    while (u < nf && m.face_material[size_t(order[u])] == mat) ++u;
    runs.push_back({mat, t, u - t});
    t = u;
  }
}

// The mesh (and its landmarks' triangles) with its triangles in `order`; polygons stay whole
// because a polygon's triangles are consecutive and share one material.
void reorder_triangles(Mesh& m, Landmarks& lm, const std::vector<int32_t>& order) {
  const auto nf = static_cast<Eigen::Index>(order.size());
  std::vector<int32_t> new_of(order.size());
  for (size_t t = 0; t < order.size(); ++t) new_of[size_t(order[t])] = static_cast<int32_t>(t);
  MatrixX3i F(nf, 3), FUV(m.has_uv() ? nf : 0, 3);
  std::vector<int32_t> fm(order.size());
  for (Eigen::Index t = 0; t < nf; ++t) {
    F.row(t) = m.F.row(order[size_t(t)]);
    if (m.has_uv()) FUV.row(t) = m.FUV.row(order[size_t(t)]);
    fm[size_t(t)] = m.face_material[size_t(order[size_t(t)])];
  }
  if (m.face_polygon.size() == order.size()) {
    std::vector<int32_t> face_polygon(order.size()), sizes;
    int32_t last = -1;
    for (size_t t = 0; t < order.size(); ++t) {
      const int32_t p = m.face_polygon[size_t(order[t])];
      if (p != last) {
        sizes.push_back(m.polygon_sizes[size_t(p)]);
        last = p;
      }
      face_polygon[t] = static_cast<int32_t>(sizes.size() - 1);
    }
    m.face_polygon = std::move(face_polygon);
    m.polygon_sizes = std::move(sizes);
  }
  m.F = std::move(F);
  if (m.has_uv()) m.FUV = std::move(FUV);
  m.face_material = std::move(fm);
  for (SurfacePoint& p : lm.points)
    if (p.triangle >= 0) p.triangle = new_of[size_t(p.triangle)];
}

// glTF textures, samplers and images for the mesh's materials; returns the glTF material index
// of each of the mesh's materials.
std::vector<int> add_materials(tinygltf::Model& model, const Mesh& m) {
  std::vector<int> image_index(m.images.size(), -1);
  std::map<std::array<int, 4>, int> sampler_of;
  std::map<std::pair<int, int>, int> texture_of;  // (image, sampler) -> texture
  auto texture = [&](const TextureSlot& slot) -> int {
    if (slot.image < 0) return -1;
    int& img = image_index[size_t(slot.image)];
    if (img < 0) {
      const TextureImage& ti = m.images[size_t(slot.image)];
      tinygltf::Image gi;
      gi.name = ti.name;
      gi.mimeType = ti.mime_type;
      gi.bufferView = append_gltf_buffer_view(model, ti.bytes.data(), ti.bytes.size());
      model.images.push_back(std::move(gi));
      img = static_cast<int>(model.images.size() - 1);
    }
    const std::array<int, 4> key{slot.mag_filter, slot.min_filter, slot.wrap_s, slot.wrap_t};
    auto [sit, fresh] = sampler_of.emplace(key, static_cast<int>(model.samplers.size()));
    if (fresh) {
      tinygltf::Sampler s;
      s.magFilter = slot.mag_filter > 0 ? slot.mag_filter : -1;
      s.minFilter = slot.min_filter > 0 ? slot.min_filter : -1;
      s.wrapS = slot.wrap_s;
      s.wrapT = slot.wrap_t;
      model.samplers.push_back(s);
    }
    auto [tit, tfresh] = texture_of.emplace(std::make_pair(img, sit->second), static_cast<int>(model.textures.size()));
    if (tfresh) {
      tinygltf::Texture t;
      t.source = img;
      t.sampler = sit->second;
      model.textures.push_back(t);
    }
    return tit->second;
  };
  std::vector<int> out;
  for (const Material& mat : m.materials) {
    tinygltf::Material g;
    g.name = mat.name;
    g.pbrMetallicRoughness.baseColorFactor.assign(mat.base_color.begin(), mat.base_color.end());
    g.pbrMetallicRoughness.metallicFactor = mat.metallic;
    g.pbrMetallicRoughness.roughnessFactor = mat.roughness;
    g.pbrMetallicRoughness.baseColorTexture.index = texture(mat.base_color_texture);
    g.pbrMetallicRoughness.metallicRoughnessTexture.index = texture(mat.metallic_roughness_texture);
    g.normalTexture.index = texture(mat.normal_texture);
    g.normalTexture.scale = mat.normal_texture.scale;
    g.occlusionTexture.index = texture(mat.occlusion_texture);
    g.occlusionTexture.strength = mat.occlusion_texture.scale;
    g.emissiveTexture.index = texture(mat.emissive_texture);
    g.emissiveFactor.assign(mat.emissive.begin(), mat.emissive.end());
    g.alphaMode = mat.alpha_mode;
    g.alphaCutoff = mat.alpha_cutoff;
    g.doubleSided = mat.double_sided;
    if (!mat.gltf_extensions.empty()) {
      const nlohmann::json ext = nlohmann::json::parse(mat.gltf_extensions, nullptr, false);
      if (ext.is_object())
        for (const auto& [k, v] : ext.items()) {
          g.extensions[k] = to_value(v);
          if (std::find(model.extensionsUsed.begin(), model.extensionsUsed.end(), k) == model.extensionsUsed.end())
            model.extensionsUsed.push_back(k);
        }
    }
    model.materials.push_back(std::move(g));
    out.push_back(static_cast<int>(model.materials.size() - 1));
  }
  return out;
}

}  // namespace

// The model's file: GLB when `binary` (buffer 0 as its BIN chunk), else .gltf JSON with the
// buffers embedded. Images are written as the model holds them (a bufferView, or the uri). The
// model's buffer 0 is moved out.
Result<std::string> serialize_gltf(tinygltf::Model& model, bool binary, const std::string& name) {
  std::string bytes;
  tinygltf::TinyGLTF writer;
  writer.SetImageWriter(nullptr, nullptr);  // images stay as they are: never re-encoded
  if (!binary) {
    std::ostringstream out;
    if (!writer.WriteGltfSceneToStream(&model, out, /*prettyPrint=*/true, false) || !out)
      return error(name + ": the glTF writer failed");
    bytes = std::move(out).str();
  } else {
    // tinygltf writes the JSON only; the GLB container (glTF 2.0 §4.4) is put together here
    // around it. Its own GLB path copies the binary buffer into a vector and then into the
    // stream (growing), three copies of ~25 MB for 57 shapes on 40k vertices, 0.3-0.45 s of
    // page faults on the machine of bench/README.md; now the buffer is copied once, into the
    // file's bytes.
    std::vector<unsigned char> bin = std::move(model.buffers[0].data);
    model.buffers[0].data.clear();
    std::ostringstream out;
    if (!writer.WriteGltfSceneToStream(&model, out, /*prettyPrint=*/false, true) || !out)
      return error(name + ": the glTF writer failed");
    const std::string shell = std::move(out).str();  // header, JSON chunk, no BIN chunk
    uint32_t json_length = 0;
    if (shell.size() < 20) return error(name + ": the glTF writer failed (short GLB)");
    std::memcpy(&json_length, shell.data() + 12, 4);
    if (shell.size() < 20 + size_t(json_length)) return error(name + ": the glTF writer failed (short JSON chunk)");
    nlohmann::json doc = nlohmann::json::parse(shell.begin() + 20, shell.begin() + 20 + json_length, nullptr, false);
    if (doc.is_discarded() || !doc.contains("buffers") || doc["buffers"].empty())
      return error(name + ": the glTF writer failed (no buffer in its JSON)");
    doc["buffers"][0]["byteLength"] = bin.size();
    std::string json = doc.dump();
    json.append((4 - json.size() % 4) % 4, ' ');
    const size_t bin_padded = bin.size() + (4 - bin.size() % 4) % 4;
    const size_t total = 12 + 8 + json.size() + (bin.empty() ? 0 : 8 + bin_padded);
    if (total > 0xffffffffu) return error(name + ": the GLB would exceed 4 GiB, the format's limit");
    auto put32 = [&bytes](uint32_t v) { bytes.append(reinterpret_cast<const char*>(&v), 4); };
    bytes.reserve(total);
    put32(0x46546C67u);  // "glTF"
    put32(2);
    put32(uint32_t(total));
    put32(uint32_t(json.size()));
    put32(0x4E4F534Au);  // "JSON"
    bytes += json;
    if (!bin.empty()) {
      put32(uint32_t(bin_padded));
      put32(0x004E4942u);  // "BIN\0"
      bytes.append(reinterpret_cast<const char*>(bin.data()), bin.size());
      bytes.append(bin_padded - bin.size(), '\0');
    }
  }
  return bytes;
}

Result<std::string> encode_gltf(const Rig& rig, bool binary, const std::string& name, const GltfWriteOptions& options,
                                GltfWriteStats* stats) {
  FX_RETURN_IF_ERROR(validate_rig(rig, name));
  // One primitive per material, sharing the vertices and targets (an importer shows the
  // materials as the mesh's slots); without materials, one primitive.
  std::vector<int32_t> order;
  std::vector<MaterialRun> material_runs;
  material_order(rig.neutral, order, material_runs);
  const bool reordered = !std::is_sorted(order.begin(), order.end());
  Mesh reordered_mesh;
  Landmarks reordered_landmarks;
  if (reordered) {
    reordered_mesh = rig.neutral;
    reordered_landmarks = rig.landmarks;
    reorder_triangles(reordered_mesh, reordered_landmarks, order);
  }
  const Mesh& m = reordered ? reordered_mesh : rig.neutral;
  const Landmarks& landmarks = reordered ? reordered_landmarks : rig.landmarks;
  const GltfVertices gv = split_uv_seams(m);
  const size_t ng = gv.source.size();

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "facexfer";
  ModelBuilder b(model);
  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;

  auto gather3 = [&](const MatrixX3f& X) {  // per glTF vertex, from its mesh vertex
    std::vector<float> out(ng * 3);
    for (size_t i = 0; i < ng; ++i)
      for (int c = 0; c < 3; ++c) out[3 * i + static_cast<size_t>(c)] = X(gv.source[i], c);
    return out;
  };

  // Indices, per primitive: uint16 when every index fits below 65535 (65535 itself is the
  // primitive-restart value that glTF forbids in a triangle list).
  std::vector<int> run_indices;
  for (const MaterialRun& run : material_runs) {
    const int32_t* first = gv.F.data() + 3 * run.first;
    const size_t ni = run.count * 3;
    if (ng < 65535) {
      std::vector<uint16_t> idx(ni);
      for (size_t i = 0; i < ni; ++i) idx[i] = static_cast<uint16_t>(first[i]);
      run_indices.push_back(b.accessor(b.view(idx.data(), idx.size() * 2, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                                       TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_SCALAR, ni));
    } else {
      std::vector<uint32_t> idx(first, first + ni);
      run_indices.push_back(b.accessor(b.view(idx.data(), idx.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                                       TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, ni));
    }
  }

  {
    std::vector<float> pos = gather3(m.V);
    std::vector<double> mn, mx;
    min_max3(pos, mn, mx);  // required for POSITION (bounding volumes, culling)
    prim.attributes["POSITION"] = b.accessor(b.view(pos.data(), pos.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                                             TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, ng, mn, mx);
  }
  if (m.F.rows() > 0) {
    std::vector<float> nrm = gather3(unit_vertex_normals(m.V, m.F));
    prim.attributes["NORMAL"] = b.accessor(b.view(nrm.data(), nrm.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                                           TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, ng);
  }
  if (!gv.uv.empty())
    prim.attributes["TEXCOORD_0"] = b.accessor(b.view(gv.uv.data(), gv.uv.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                                               TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, ng);
  if (m.has_colors()) {
    std::vector<float> col = gather3(m.C);
    prim.attributes["COLOR_0"] = b.accessor(b.view(col.data(), col.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                                            TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, ng);
  }
  if (ng > static_cast<size_t>(m.V.rows())) {
    // Vertex attributes may not be UNSIGNED_INT (glTF §3.7.2.1; the validator rejects it), so the
    // map is stored as floats, which hold every integer up to 2^24 exactly.
    if (m.V.rows() > (1 << 24))
      return error(name + ": " + std::to_string(m.V.rows()) + " vertices with UV seams: more than the 16,777,216 "
                   "that the glTF vertex map can name");
    std::vector<float> src(gv.source.begin(), gv.source.end());
    prim.attributes[kVertexAttribute] = b.accessor(b.view(src.data(), src.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                                                   TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR, ng);
  }

  int sparse_targets = 0;
  for (size_t k = 0; k < rig.deltas.size(); ++k) {
    bool sparse = false;
    prim.targets.push_back({{"POSITION", add_target_accessor(b, gather3(rig.deltas[k]), ng, options.allow_sparse, &sparse)}});
    sparse_targets += sparse ? 1 : 0;
  }

  tinygltf::Mesh mesh;
  mesh.name = "face";
  const std::vector<int> materials = add_materials(model, m);
  for (size_t r = 0; r < material_runs.size(); ++r) {
    tinygltf::Primitive p = prim;  // the same attributes and targets; its own triangles
    p.indices = run_indices[r];
    p.material = material_runs[r].material >= 0 ? materials[size_t(material_runs[r].material)] : -1;
    mesh.primitives.push_back(std::move(p));
  }
  nlohmann::json extras = nlohmann::json::object();
  if (!rig.names.empty()) extras["targetNames"] = rig.names;
  nlohmann::json ours = {{"version", 1}};
  if (!landmarks.empty()) ours["landmarks"] = internal::landmarks_to_json(landmarks);
  if (nlohmann::json runs = polygon_runs(m); !runs.empty()) ours["polygons"] = runs;
  if (ng > static_cast<size_t>(m.V.rows())) ours["vertexAttribute"] = kVertexAttribute;
  extras["facexfer"] = ours;
  mesh.extras = to_value(extras);
  model.meshes.push_back(std::move(mesh));

  tinygltf::Node node;
  node.mesh = 0;
  node.name = "face";
  model.nodes.push_back(std::move(node));
  tinygltf::Scene scene;
  scene.nodes = {0};
  model.scenes.push_back(std::move(scene));
  model.defaultScene = 0;

  FX_ASSIGN_OR_RETURN(std::string bytes, serialize_gltf(model, binary, name));
  if (stats) {
    stats->gltf_vertices = static_cast<int64_t>(ng);
    stats->sparse_targets = sparse_targets;
    stats->dense_targets = static_cast<int>(rig.deltas.size()) - sparse_targets;
    stats->bytes = static_cast<int64_t>(bytes.size());
  }
  return bytes;
}

Status write_gltf(const Rig& rig, const std::filesystem::path& path, const GltfWriteOptions& options,
                  GltfWriteStats* stats) {
  const std::string ext = lower_extension(path);
  if (ext != ".glb" && ext != ".gltf")
    return error(path.string() + ": a glTF file must end in .glb (binary) or .gltf (JSON), not '" + ext + "'");
  FX_ASSIGN_OR_RETURN(std::string bytes, encode_gltf(rig, ext == ".glb", path.string(), options, stats));
  return write_file_atomically(path, bytes);
}

Status add_gltf_morph_animation(tinygltf::Model& model, const std::vector<int>& nodes, const GltfMorphAnimation& animation,
                                size_t shapes, const std::string& what) {
  const std::vector<float>& times = animation.times;
  const Eigen::MatrixXf& weights = animation.weights;
  if (times.empty()) return error(what + ": an animation needs at least one frame");
  if (weights.rows() != static_cast<Eigen::Index>(times.size()) || weights.cols() != static_cast<Eigen::Index>(shapes))
    return error(what + ": animation weights are " + std::to_string(weights.rows()) + " x " +
                 std::to_string(weights.cols()) + ", expected " + std::to_string(times.size()) + " frames x " +
                 std::to_string(shapes) + " shapes");
  if (shapes == 0) return error(what + ": an animation of morph weights needs morph targets");
  for (size_t f = 0; f < times.size(); ++f)
    if (!std::isfinite(times[f]) || (f && times[f] <= times[f - 1]))
      return error(what + ": frame times must be finite and increasing (frame " + std::to_string(f) + ")");
  if (!weights.allFinite()) return error(what + ": animation weights must be finite");
  if (model.buffers.empty()) model.buffers.resize(1);
  ModelBuilder b(model);
  const int in = b.accessor(b.view(times.data(), times.size() * sizeof(float), 0), TINYGLTF_COMPONENT_TYPE_FLOAT,
                            TINYGLTF_TYPE_SCALAR, times.size(), {times.front()}, {times.back()});
  // Row-major frames x shapes: the weights of frame 0, then frame 1... (glTF's layout).
  std::vector<float> packed(static_cast<size_t>(weights.size()));
  for (Eigen::Index f = 0; f < weights.rows(); ++f)
    for (Eigen::Index k = 0; k < weights.cols(); ++k) packed[size_t(f * weights.cols() + k)] = weights(f, k);
  const int out = b.accessor(b.view(packed.data(), packed.size() * sizeof(float), 0), TINYGLTF_COMPONENT_TYPE_FLOAT,
                             TINYGLTF_TYPE_SCALAR, packed.size());
  model.buffers[0].data.resize((model.buffers[0].data.size() + 3) / 4 * 4, 0);
  tinygltf::Animation anim;
  anim.name = animation.name;
  tinygltf::AnimationSampler sampler;
  sampler.input = in;
  sampler.output = out;
  sampler.interpolation = "LINEAR";
  anim.samplers.push_back(sampler);
  for (int node : nodes) {
    tinygltf::AnimationChannel channel;
    channel.sampler = 0;
    channel.target_node = node;
    channel.target_path = "weights";
    anim.channels.push_back(channel);
  }
  model.animations.push_back(anim);
  return ok_status();
}

namespace {
// Reading's, below.
bool plain_data_extension(const std::string& name);
std::vector<std::string> unique_target_names(const tinygltf::Mesh& mesh);
Status raw_elements(const tinygltf::Model& model, int index, std::vector<unsigned char>& out, size_t* elem,
                    const std::string& what);
Status primitive_triangles(const tinygltf::Model& model, const tinygltf::Primitive& prim, size_t ng,
                           const std::string& where, std::vector<int32_t>& tri);

// Accessor `index` with `extra` more elements, copies of its elements extra[j] (raw bytes: any
// component type, normalisation and min/max as they were, since copies add no new values), as a
// new accessor in a view of its own (elements padded to 4 bytes, as vertex attributes must be).
Result<int> extended_accessor(tinygltf::Model& model, int index, const std::vector<int32_t>& extra, const std::string& what) {
  std::vector<unsigned char> raw;
  size_t elem = 0;
  FX_RETURN_IF_ERROR(raw_elements(model, index, raw, &elem, what));
  tinygltf::Accessor a = model.accessors[size_t(index)];
  const size_t n = a.count, stride = (elem + 3) / 4 * 4;
  std::vector<unsigned char> out((n + extra.size()) * stride, 0);
  for (size_t i = 0; i < n; ++i) std::memcpy(out.data() + i * stride, raw.data() + i * elem, elem);
  for (size_t j = 0; j < extra.size(); ++j)
    std::memcpy(out.data() + (n + j) * stride, raw.data() + size_t(extra[j]) * elem, elem);
  a.bufferView = append_gltf_buffer_view(model, out.data(), out.size(), TINYGLTF_TARGET_ARRAY_BUFFER);
  if (stride != elem) model.bufferViews[size_t(a.bufferView)].byteStride = stride;
  a.byteOffset = 0;
  a.count = n + extra.size();
  a.sparse.isSparse = false;
  a.sparse.count = 0;
  model.accessors.push_back(a);
  return static_cast<int>(model.accessors.size()) - 1;
}

// Drops the accessors no part of the model uses (the morph targets, attributes, indices and
// animation outputs write_gltf_scene replaced, and any the file had unused) and then the buffer
// views nothing uses, packing buffer 0 (the only one) anew: without this, every transfer onto its
// own output would carry the earlier targets along (a 57-shape head grew by 5.3 MB a run). Only
// where the file's extensions are known not to refer to accessors or buffer views (materials,
// texture transforms and formats, lights, quantization); with any other (Draco, meshopt,
// instancing) the model is left as it is.
void prune_unreferenced(tinygltf::Model& model) {
  for (const std::string& e : model.extensionsUsed)
    if (!plain_data_extension(e)) return;
  if (model.buffers.size() != 1) return;
  for (const tinygltf::BufferView& v : model.bufferViews)
    if (v.buffer != 0 || v.byteOffset + v.byteLength > model.buffers[0].data.size()) return;  // not ours to repack
  std::vector<int> used(model.accessors.size(), 0);
  auto use = [&](int a) {
    if (a >= 0 && size_t(a) < used.size()) used[size_t(a)] = 1;
  };
  for (const tinygltf::Mesh& m : model.meshes)
    for (const tinygltf::Primitive& p : m.primitives) {
      for (const auto& [k, a] : p.attributes) use(a);
      use(p.indices);
      for (const auto& t : p.targets)
        for (const auto& [k, a] : t) use(a);
    }
  for (const tinygltf::Skin& sk : model.skins) use(sk.inverseBindMatrices);
  for (const tinygltf::Animation& an : model.animations)
    for (const tinygltf::AnimationSampler& sa : an.samplers) {
      use(sa.input);
      use(sa.output);
    }
  std::vector<int> new_accessor(model.accessors.size(), -1);
  std::vector<tinygltf::Accessor> accessors;
  for (size_t i = 0; i < model.accessors.size(); ++i)
    if (used[i]) {
      new_accessor[i] = static_cast<int>(accessors.size());
      accessors.push_back(std::move(model.accessors[i]));
    }
  auto remap = [&](int& a) {
    if (a >= 0 && size_t(a) < new_accessor.size()) a = new_accessor[size_t(a)];
  };
  for (tinygltf::Mesh& m : model.meshes)
    for (tinygltf::Primitive& p : m.primitives) {
      for (auto& [k, a] : p.attributes) remap(a);
      remap(p.indices);
      for (auto& t : p.targets)
        for (auto& [k, a] : t) remap(a);
    }
  for (tinygltf::Skin& sk : model.skins) remap(sk.inverseBindMatrices);
  for (tinygltf::Animation& an : model.animations)
    for (tinygltf::AnimationSampler& sa : an.samplers) {
      remap(sa.input);
      remap(sa.output);
    }
  model.accessors = std::move(accessors);

  // Buffer views: those of the accessors left (and their sparse parts) and of images.
  std::vector<int> view_used(model.bufferViews.size(), 0);
  auto use_view = [&](int v) {
    if (v >= 0 && size_t(v) < view_used.size()) view_used[size_t(v)] = 1;
  };
  for (const tinygltf::Accessor& a : model.accessors) {
    use_view(a.bufferView);
    if (a.sparse.isSparse) {
      use_view(a.sparse.indices.bufferView);
      use_view(a.sparse.values.bufferView);
    }
  }
  for (const tinygltf::Image& im : model.images) use_view(im.bufferView);
  std::vector<int> new_view(model.bufferViews.size(), -1);
  std::vector<tinygltf::BufferView> views;
  std::vector<unsigned char> data;
  const std::vector<unsigned char>& old = model.buffers[0].data;
  for (size_t i = 0; i < model.bufferViews.size(); ++i) {
    if (!view_used[i]) continue;
    tinygltf::BufferView v = std::move(model.bufferViews[i]);
    data.resize((data.size() + 3) / 4 * 4, 0);  // components are at most 4 bytes: 4-byte starts keep them aligned
    const size_t at = data.size();
    data.insert(data.end(), old.begin() + std::ptrdiff_t(v.byteOffset), old.begin() + std::ptrdiff_t(v.byteOffset + v.byteLength));
    v.byteOffset = at;
    new_view[i] = static_cast<int>(views.size());
    views.push_back(std::move(v));
  }
  auto remap_view = [&](int& v) {
    if (v >= 0 && size_t(v) < new_view.size()) v = new_view[size_t(v)];
  };
  for (tinygltf::Accessor& a : model.accessors) {
    remap_view(a.bufferView);
    if (a.sparse.isSparse) {
      remap_view(a.sparse.indices.bufferView);
      remap_view(a.sparse.values.bufferView);
    }
  }
  for (tinygltf::Image& im : model.images) remap_view(im.bufferView);
  data.resize((data.size() + 3) / 4 * 4, 0);
  model.bufferViews = std::move(views);
  model.buffers[0].data = std::move(data);
}

// The rig's vertex copies (rig vertices nv0.. copying copied_from[i], some triangles of F moved
// onto them: transfer::cut_mouth) made in the file's mesh of `blk`: a glTF vertex whose rig vertex
// a triangle now takes as a copy gets a glTF copy with all its attributes (skin weights, UVs,
// facexfer's seam map naming the copy), appended to every attribute of the block's primitives,
// and those triangles take it. A glTF triangle is found among F's by its rig corners before the
// cut, in any order (a mirroring node reverses them). `vertex` (the block's rig vertex per glTF
// vertex) gets the copies' entries, and `position` the block's POSITION accessor after it.
// Primitives whose triangles change are written as TRIANGLES.
Status add_vertex_copies(tinygltf::Model& model, const GltfOrigin::Block& blk, const MatrixX3i& F, int64_t nv0,
                         const std::vector<int32_t>& copied_from, const std::string& name, std::vector<int32_t>& vertex,
                         int* position) {
  *position = blk.position;
  auto original = [&](int32_t v) { return v >= nv0 ? copied_from[size_t(v - nv0)] : v; };
  std::map<std::array<int32_t, 3>, Eigen::Index> triangle_of;  // sorted corners before the cut -> triangle
  for (Eigen::Index t = 0; t < F.rows(); ++t) {
    std::array<int32_t, 3> k{original(F(t, 0)), original(F(t, 1)), original(F(t, 2))};
    std::sort(k.begin(), k.end());
    triangle_of.emplace(k, t);
  }
  const size_t ng = vertex.size();
  tinygltf::Mesh& mesh = model.meshes[size_t(blk.mesh)];
  std::map<std::pair<int32_t, int32_t>, int32_t> copy_of;  // (glTF vertex, rig copy) -> its glTF copy
  std::vector<std::pair<int32_t, int32_t>> wanted;          // (rig copy, glTF vertex), in the order found
  std::vector<std::vector<int32_t>> triangles(mesh.primitives.size());
  std::vector<std::vector<std::pair<size_t, int32_t>>> moved(mesh.primitives.size());  // (corner, rig copy)
  for (size_t p = 0; p < mesh.primitives.size(); ++p) {
    const tinygltf::Primitive& prim = mesh.primitives[p];
    const auto pos = prim.attributes.find("POSITION");
    if (pos == prim.attributes.end() || pos->second != blk.position) continue;
    FX_RETURN_IF_ERROR(primitive_triangles(model, prim, ng, name + ": mesh " + std::to_string(blk.mesh), triangles[p]));
    for (size_t k = 0; k + 2 < triangles[p].size(); k += 3) {
      std::array<int32_t, 3> key{};
      for (int c = 0; c < 3; ++c) key[size_t(c)] = vertex[size_t(triangles[p][k + size_t(c)])];
      std::sort(key.begin(), key.end());
      const auto it = triangle_of.find(key);
      if (it == triangle_of.end()) continue;
      for (int c = 0; c < 3; ++c) {
        const int32_t g = triangles[p][k + size_t(c)];
        for (int j = 0; j < 3; ++j) {
          const int32_t w = F(it->second, j);
          if (w < nv0 || original(w) != vertex[size_t(g)]) continue;
          moved[p].push_back({k + size_t(c), w});
          if (copy_of.emplace(std::make_pair(g, w), -1).second) wanted.push_back({w, g});
          break;
        }
      }
    }
  }
  if (wanted.empty()) return ok_status();
  // The glTF copies in the rig copies' order: a file without a seam map (glTF vertex = rig
  // vertex) reads back with the rig's numbering.
  std::stable_sort(wanted.begin(), wanted.end());
  std::vector<int32_t> extra;
  for (const auto& [w, g] : wanted) {
    copy_of[{g, w}] = static_cast<int32_t>(ng + extra.size());
    extra.push_back(g);
    vertex.push_back(w);
  }
  std::map<int, int> extended;  // old attribute accessor -> with the copies
  for (size_t p = 0; p < mesh.primitives.size(); ++p) {
    tinygltf::Primitive& prim = mesh.primitives[p];
    const auto pos = prim.attributes.find("POSITION");
    if (pos == prim.attributes.end() || pos->second != blk.position) continue;
    for (auto& [key, acc] : prim.attributes) {
      auto it = extended.find(acc);
      if (it == extended.end()) {
        if (acc < 0 || acc >= int(model.accessors.size()) || model.accessors[size_t(acc)].count != ng)
          return error(name + ": mesh " + std::to_string(blk.mesh) + " attribute " + key + " does not have one entry per vertex");
        FX_ASSIGN_OR_RETURN(int grown, extended_accessor(model, acc, extra, name + " " + key));
        if (key == kVertexAttribute) {
          // facexfer's seam map, which names the mesh's own vertices (the rig's less the block's
          // first, read_gltf's numbering): a copy names a new one after them, in the rig copies'
          // order, as a reading of this mesh numbers it.
          const int32_t base = *std::min_element(vertex.begin(), vertex.begin() + std::ptrdiff_t(ng));
          const int32_t own = *std::max_element(vertex.begin(), vertex.begin() + std::ptrdiff_t(ng)) - base + 1;
          std::map<int32_t, int32_t> new_local;  // rig copy -> its vertex in the mesh
          for (const auto& wg : wanted) new_local.emplace(wg.first, own + int32_t(new_local.size()));
          std::vector<float> map(vertex.size());
          for (size_t g = 0; g < vertex.size(); ++g)
            map[g] = float(vertex[g] < nv0 ? vertex[g] - base : new_local.at(vertex[g]));
          tinygltf::Accessor& a = model.accessors[size_t(grown)];
          a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
          a.normalized = false;
          a.minValues.clear();
          a.maxValues.clear();
          a.bufferView = append_gltf_buffer_view(model, map.data(), map.size() * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER);
        }
        it = extended.emplace(acc, grown).first;
        if (key == "POSITION") *position = grown;
      }
      acc = it->second;
    }
    // Unchanged triangles keep their indices, except where the primitive has none: it draws its
    // vertices in order, and the copies appended would be drawn too.
    if (moved[p].empty() && prim.indices >= 0) continue;
    for (const auto& [corner, w] : moved[p]) triangles[p][corner] = copy_of.at({triangles[p][corner], w});
    const size_t n = ng + extra.size();
    int view = -1;
    int type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    if (n <= 65535) {
      std::vector<uint16_t> idx(triangles[p].begin(), triangles[p].end());
      view = append_gltf_buffer_view(model, idx.data(), idx.size() * sizeof(uint16_t), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
      type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
    } else {
      std::vector<uint32_t> idx(triangles[p].begin(), triangles[p].end());
      view = append_gltf_buffer_view(model, idx.data(), idx.size() * sizeof(uint32_t), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    }
    tinygltf::Accessor ia;
    ia.bufferView = view;
    ia.componentType = type;
    ia.type = TINYGLTF_TYPE_SCALAR;
    ia.count = triangles[p].size();
    model.accessors.push_back(ia);
    prim.indices = static_cast<int>(model.accessors.size()) - 1;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
  }
  return ok_status();
}
}  // namespace

Status write_gltf_scene(const std::filesystem::path& input, const GltfOrigin& origin, const Rig& rig,
                        const std::filesystem::path& output, const GltfWriteOptions& options, GltfSceneStats* stats,
                        const GltfMorphAnimation* animation, const std::vector<int32_t>& copied_from,
                        const Mesh* material_from) {
  const std::string ext = lower_extension(output);
  if (ext != ".glb" && ext != ".gltf")
    return error(output.string() + ": a glTF file must end in .glb (binary) or .gltf (JSON), not '" + ext + "'");
  const std::string name = input.string();
  tinygltf::Model model;
  FX_RETURN_IF_ERROR(load_gltf_model(input, model));
  // The rig must be the one read from this file (every block's vertices among its rows), with
  // `copied_from`'s copies after them.
  const int64_t nv0 = rig.neutral.num_vertices() - static_cast<int64_t>(copied_from.size());
  for (int32_t v : copied_from)
    if (v < 0 || v >= nv0) return error(name + ": a copied vertex is not one of the rig's own");
  for (const GltfOrigin::Block& b : origin.blocks) {
    if (b.mesh < 0 || b.mesh >= int(model.meshes.size()) || b.position < 0 || b.position >= int(model.accessors.size()) ||
        model.accessors[size_t(b.position)].count != b.vertex.size())
      return error(name + ": the file does not hold the meshes the rig was read from");
    for (int32_t v : b.vertex)
      if (v < 0 || v >= nv0)
        return error(name + ": the rig (" + std::to_string(rig.neutral.num_vertices()) +
                     " vertices) is not the one read from this file");
  }
  for (const MatrixX3f& d : rig.deltas)
    if (d.rows() != rig.neutral.num_vertices()) return error(name + ": a shape does not have a row per vertex");
  std::map<int, std::map<int, size_t>> block_of;  // mesh -> POSITION accessor -> block
  for (size_t i = 0; i < origin.blocks.size(); ++i) {
    const GltfOrigin::Block& b = origin.blocks[i];
    if (!block_of[b.mesh].emplace(b.position, i).second)
      return error(name + ": mesh " + std::to_string(b.mesh) + " is placed by two nodes; one set of morph targets "
                   "cannot serve both (pick one with --target-meshes)");
  }

  // One buffer (a GLB holds one) and images inside it: external .bin files and image files are
  // embedded, so the output stands on its own wherever it is written.
  if (model.buffers.empty()) model.buffers.resize(1);
  std::vector<size_t> base(model.buffers.size(), 0);
  for (size_t i = 1; i < model.buffers.size(); ++i) {
    auto& b0 = model.buffers[0].data;
    while (b0.size() % 4) b0.push_back(0);
    base[i] = b0.size();
    b0.insert(b0.end(), model.buffers[i].data.begin(), model.buffers[i].data.end());
  }
  for (tinygltf::BufferView& v : model.bufferViews) {
    v.byteOffset += base[size_t(v.buffer)];
    v.buffer = 0;
  }
  model.buffers.resize(1);
  model.buffers[0].uri.clear();
  for (tinygltf::Image& im : model.images) {
    if (im.bufferView >= 0 || im.uri.rfind("data:", 0) == 0) {
      im.image.clear();  // the bytes stay where they are in the file
      continue;
    }
    const std::string bytes(im.image.begin(), im.image.end());
    if (bytes.empty()) continue;  // not found on reading: the reference stays as it was
    im.mimeType = image_mime_type(bytes);
    im.bufferView = append_gltf_buffer_view(model, bytes.data(), bytes.size());
    im.uri.clear();
    im.image.clear();
  }

  // Per block, the rig vertex of each glTF vertex (the copies' appended below).
  std::vector<std::vector<int32_t>> block_vertex(origin.blocks.size());
  for (size_t i = 0; i < origin.blocks.size(); ++i) block_vertex[i] = origin.blocks[i].vertex;
  // Each block takes the copies of its own vertices (a rig vertex comes from one block: the
  // head's lips, never the teeth or the body beside it).
  for (size_t i = 0; i < origin.blocks.size() && !copied_from.empty(); ++i) {
    int position = -1;
    FX_RETURN_IF_ERROR(add_vertex_copies(model, origin.blocks[i], rig.neutral.F, nv0, copied_from, name, block_vertex[i],
                                         &position));
    if (position == origin.blocks[i].position) continue;
    std::map<int, size_t>& blocks = block_of[origin.blocks[i].mesh];  // the block's primitives now point at this one
    blocks.erase(origin.blocks[i].position);
    blocks.emplace(position, i);
  }
  if (!copied_from.empty()) {
    size_t taken = 0;
    for (size_t i = 0; i < origin.blocks.size(); ++i) taken += block_vertex[i].size() - origin.blocks[i].vertex.size();
    if (taken == 0) return error(name + ": no triangle of the file takes the rig's added vertices");
  }

  // The morph targets, one accessor per shape and block (the primitives of a block share them),
  // in each mesh's own frame.
  ModelBuilder b(model);
  std::vector<std::vector<int>> accessors(origin.blocks.size());
  for (size_t i = 0; i < origin.blocks.size(); ++i) {
    const GltfOrigin::Block& blk = origin.blocks[i];
    const Eigen::Matrix3d to_local = blk.linear.inverse();
    const bool turned = !blk.linear.isIdentity(0.0);
    const size_t ng = block_vertex[i].size();
    for (const MatrixX3f& D : rig.deltas) {
      std::vector<float> d(3 * ng);
      for (size_t g = 0; g < ng; ++g) {
        Eigen::Vector3d q = D.row(block_vertex[i][g]).cast<double>().transpose();
        if (turned) q = to_local * q;
        for (int c = 0; c < 3; ++c) d[3 * g + size_t(c)] = static_cast<float>(q[c]);
      }
      bool sparse = false;
      accessors[i].push_back(add_target_accessor(b, d, ng, options.allow_sparse, &sparse));
    }
  }
  // A mesh whose own targets are the rig's first ones, by name (the target's own morph targets
  // kept before the new ones: transfer::with_target_shapes), keeps what drives them: its default
  // weights, its nodes' weights and the animations of its weights, each padded with zeros for the
  // targets added. On any other mesh those were for targets that are gone: the weights start at
  // zero and the animations of them are dropped.
  std::map<int, size_t> own_count;  // mesh -> its own target count, where they lead the rig's
  bool landmarks_written = false;
  const int added_material = material_from && !material_from->materials.empty() ? add_materials(model, *material_from)[0] : -1;
  for (const auto& [mesh_index, blocks] : block_of) {
    tinygltf::Mesh& mesh = model.meshes[size_t(mesh_index)];
    const std::vector<std::string> own = unique_target_names(mesh);
    const bool kept = !own.empty() && own.size() <= rig.names.size() && std::equal(own.begin(), own.end(), rig.names.begin());
    if (kept) own_count[mesh_index] = own.size();
    for (size_t p = 0; p < mesh.primitives.size(); ++p) {
      tinygltf::Primitive& prim = mesh.primitives[p];
      const auto it = blocks.find(prim.attributes.count("POSITION") ? prim.attributes.at("POSITION") : -1);
      if (it == blocks.end()) return error(name + ": mesh " + std::to_string(mesh_index) + " has a primitive the rig was not read from");
      if (added_material >= 0) {
        const std::string where = name + ": mesh " + std::to_string(mesh_index) + " ('" + mesh.name + "') primitive " + std::to_string(p);
        if (prim.material >= 0) return error(where + " has a material of its own; a texture is given only to a mesh without");
        if (!prim.attributes.count("TEXCOORD_0"))
          return error(where + " has no texture coordinates (TEXCOORD_0), so a texture cannot be laid on it");
        prim.material = added_material;
      }
      prim.targets.clear();
      for (int acc : accessors[it->second]) prim.targets.push_back({{"POSITION", acc}});
      nlohmann::json pe = from_value(prim.extras);
      if (pe.is_object() && pe.contains("targetNames")) {
        pe.erase("targetNames");
        prim.extras = pe.empty() ? tinygltf::Value() : to_value(pe);
      }
    }
    std::vector<double> weights(rig.deltas.size(), 0.0);
    if (kept && mesh.weights.size() == own.size()) std::copy(mesh.weights.begin(), mesh.weights.end(), weights.begin());
    mesh.weights = std::move(weights);
    nlohmann::json extras = from_value(mesh.extras);
    if (!extras.is_object()) extras = nlohmann::json::object();
    extras["targetNames"] = rig.names;
    // The landmarks go where write_gltf puts them, on a rig read from this one mesh: they index
    // its triangles and vertices as read_gltf numbers them when it reads that mesh alone.
    if (!rig.landmarks.empty() && origin.blocks.size() == 1) {
      if (!extras["facexfer"].is_object()) extras["facexfer"] = nlohmann::json::object();
      extras["facexfer"]["landmarks"] = internal::landmarks_to_json(rig.landmarks);
      landmarks_written = true;
    }
    mesh.extras = to_value(extras);
  }

  std::set<int> changed_nodes;
  std::map<int, size_t> node_own;  // node -> its mesh's own target count, where they were kept
  for (size_t n = 0; n < model.nodes.size(); ++n) {
    tinygltf::Node& node = model.nodes[n];
    if (!block_of.count(node.mesh)) continue;
    changed_nodes.insert(static_cast<int>(n));
    const auto own = own_count.find(node.mesh);
    if (own != own_count.end()) node_own[static_cast<int>(n)] = own->second;
    if (own != own_count.end() && node.weights.size() == own->second)
      node.weights.resize(rig.deltas.size(), 0.0);
    else
      node.weights.clear();  // a node's own weights were for the old targets
  }
  int dropped = 0, padded = 0;
  for (tinygltf::Animation& anim : model.animations) {
    // Channels of kept targets' weights get a copy of their sampler whose keyframes hold a
    // weight for every target (0 for the new ones); the others go.
    std::map<std::pair<int, size_t>, int> padded_sampler;  // (sampler, targets) -> padded sampler
    const size_t before = anim.channels.size();
    std::vector<tinygltf::AnimationChannel> channels;
    for (tinygltf::AnimationChannel& c : anim.channels) {
      if (c.target_path != "weights" || !changed_nodes.count(c.target_node)) {
        channels.push_back(c);
        continue;
      }
      const auto own = node_own.find(c.target_node);
      if (own == node_own.end() || c.sampler < 0 || c.sampler >= int(anim.samplers.size())) continue;
      const size_t k = own->second, n = rig.deltas.size();
      const auto key = std::make_pair(c.sampler, n);
      if (const auto it = padded_sampler.find(key); it != padded_sampler.end()) {
        c.sampler = it->second;
        channels.push_back(c);
        continue;
      }
      tinygltf::AnimationSampler s = anim.samplers[size_t(c.sampler)];
      if (s.input < 0 || s.input >= int(model.accessors.size()) || s.output < 0 || s.output >= int(model.accessors.size()))
        continue;
      const size_t keys = model.accessors[size_t(s.input)].count * (s.interpolation == "CUBICSPLINE" ? 3 : 1);
      std::vector<double> old;
      if (keys == 0 || model.accessors[size_t(s.output)].count != keys * k ||
          !read_gltf_accessor(model, s.output, 1, old, name + ": an animation of morph weights").ok())
        continue;
      std::vector<float> w(keys * n, 0.0f);
      for (size_t f = 0; f < keys; ++f)
        for (size_t j = 0; j < k; ++j) w[f * n + j] = static_cast<float>(old[f * k + j]);
      s.output = b.accessor(b.view(w.data(), w.size() * sizeof(float), 0), TINYGLTF_COMPONENT_TYPE_FLOAT,
                            TINYGLTF_TYPE_SCALAR, w.size());
      anim.samplers.push_back(s);
      c.sampler = static_cast<int>(anim.samplers.size()) - 1;
      padded_sampler[key] = c.sampler;
      channels.push_back(c);
    }
    anim.channels = std::move(channels);
    for (const tinygltf::AnimationChannel& c : anim.channels)
      if (c.target_path == "weights" && changed_nodes.count(c.target_node)) ++padded;
    dropped += static_cast<int>(before - anim.channels.size());
    // Samplers no channel uses any more go too (renumbered).
    std::vector<int> keep(anim.samplers.size(), -1);
    for (const tinygltf::AnimationChannel& c : anim.channels)
      if (c.sampler >= 0 && c.sampler < int(keep.size())) keep[size_t(c.sampler)] = 0;
    std::vector<tinygltf::AnimationSampler> samplers;
    for (size_t i = 0; i < anim.samplers.size(); ++i)
      if (keep[i] == 0) {
        keep[i] = static_cast<int>(samplers.size());
        samplers.push_back(anim.samplers[i]);
      }
    for (tinygltf::AnimationChannel& c : anim.channels)
      if (c.sampler >= 0 && c.sampler < int(keep.size())) c.sampler = keep[size_t(c.sampler)];
    anim.samplers = std::move(samplers);
  }
  std::erase_if(model.animations, [](const tinygltf::Animation& a) { return a.channels.empty(); });
  if (model.asset.generator.find("facexfer") == std::string::npos)
    model.asset.generator = model.asset.generator.empty() ? "facexfer" : model.asset.generator + " + facexfer";

  if (animation)
    FX_RETURN_IF_ERROR(add_gltf_morph_animation(model, std::vector<int>(changed_nodes.begin(), changed_nodes.end()),
                                                *animation, rig.deltas.size(), output.string()));
  prune_unreferenced(model);
  FX_ASSIGN_OR_RETURN(std::string bytes, serialize_gltf(model, ext == ".glb", output.string()));
  if (stats) {
    stats->meshes = static_cast<int>(block_of.size());
    stats->dropped_channels = dropped;
    stats->padded_channels = padded;
    stats->landmarks = landmarks_written;
    stats->bytes = static_cast<int64_t>(bytes.size());
  }
  return write_file_atomically(output, bytes);
}

// ---------------------------------------------------------------------------------------------
// Reading

namespace {

// Texture images are kept as their file's bytes (PNG, JPEG: glTF carries them as they are),
// never decoded, never failed on.
bool keep_image_bytes(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                      const unsigned char* bytes, int size, void*) {
  if (image && bytes && size > 0) image->image.assign(bytes, bytes + size);
  return true;
}

// One component as a double; integer components are normalised as glTF §3.11 says when the
// accessor is `normalized` (KHR_mesh_quantization files use that for positions and deltas).
double read_component(const unsigned char* p, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      int8_t x;
      std::memcpy(&x, p, 1);
      return normalized ? std::max(x / 127.0, -1.0) : x;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
      uint8_t x;
      std::memcpy(&x, p, 1);
      return normalized ? x / 255.0 : x;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t x;
      std::memcpy(&x, p, 2);
      return normalized ? std::max(x / 32767.0, -1.0) : x;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t x;
      std::memcpy(&x, p, 2);
      return normalized ? x / 65535.0 : x;
    }
    case TINYGLTF_COMPONENT_TYPE_INT: {
      int32_t x;
      std::memcpy(&x, p, 4);
      return x;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t x;
      std::memcpy(&x, p, 4);
      return x;
    }
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float x;
      std::memcpy(&x, p, 4);
      return x;
    }
    case TINYGLTF_COMPONENT_TYPE_DOUBLE: {
      double x;
      std::memcpy(&x, p, 8);
      return x;
    }
    default:
      return 0.0;
  }
}

// Byte range [offset, offset + bytes) of a bufferView must lie inside the view and its buffer.
Status view_range(const tinygltf::Model& model, int view_index, size_t offset, size_t bytes, const std::string& what,
                  const unsigned char*& data) {
  if (view_index < 0 || static_cast<size_t>(view_index) >= model.bufferViews.size())
    return error(what + ": bufferView " + std::to_string(view_index) + " does not exist");
  const tinygltf::BufferView& v = model.bufferViews[static_cast<size_t>(view_index)];
  if (v.buffer < 0 || static_cast<size_t>(v.buffer) >= model.buffers.size())
    return error(what + ": buffer " + std::to_string(v.buffer) + " does not exist");
  const auto& buf = model.buffers[static_cast<size_t>(v.buffer)].data;
  if (v.byteOffset + v.byteLength > buf.size() || offset + bytes > v.byteLength)
    return error(what + ": the data reaches past the end of its buffer (is the file truncated?)");
  data = buf.data() + v.byteOffset + offset;
  return ok_status();
}

// Accessor `index`'s elements as raw bytes, `*elem` bytes each, tightly packed (byteStride and
// sparse substitution applied; no bufferView: zeros), for copying elements of any type as they are.
Status raw_elements(const tinygltf::Model& model, int index, std::vector<unsigned char>& out, size_t* elem,
                    const std::string& what) {
  if (index < 0 || static_cast<size_t>(index) >= model.accessors.size())
    return error(what + ": accessor " + std::to_string(index) + " does not exist");
  const tinygltf::Accessor& a = model.accessors[static_cast<size_t>(index)];
  const int comps = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(a.type));
  const int csize = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(a.componentType));
  if (comps <= 0 || csize <= 0) return error(what + ": accessor " + std::to_string(index) + " has an invalid type");
  const size_t n = a.count, e = static_cast<size_t>(comps) * static_cast<size_t>(csize);
  *elem = e;
  out.assign(n * e, 0);
  if (a.bufferView >= 0 && n > 0) {
    if (static_cast<size_t>(a.bufferView) >= model.bufferViews.size())
      return error(what + ": bufferView " + std::to_string(a.bufferView) + " does not exist");
    const int stride = a.ByteStride(model.bufferViews[static_cast<size_t>(a.bufferView)]);
    if (stride <= 0) return error(what + ": accessor " + std::to_string(index) + " has an invalid byteStride");
    const unsigned char* p = nullptr;
    FX_RETURN_IF_ERROR(view_range(model, a.bufferView, a.byteOffset, (n - 1) * static_cast<size_t>(stride) + e, what, p));
    for (size_t i = 0; i < n; ++i) std::memcpy(out.data() + i * e, p + i * static_cast<size_t>(stride), e);
  }
  if (a.sparse.isSparse) {
    const auto k = static_cast<size_t>(std::max(a.sparse.count, 0));
    const int isize = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(a.sparse.indices.componentType));
    if (isize <= 0 || a.sparse.indices.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT)
      return error(what + ": sparse accessor " + std::to_string(index) + " has invalid index type");
    const unsigned char* ip = nullptr;
    const unsigned char* vp = nullptr;
    FX_RETURN_IF_ERROR(view_range(model, a.sparse.indices.bufferView, static_cast<size_t>(a.sparse.indices.byteOffset),
                                  k * static_cast<size_t>(isize), what, ip));
    FX_RETURN_IF_ERROR(view_range(model, a.sparse.values.bufferView, static_cast<size_t>(a.sparse.values.byteOffset),
                                  k * e, what, vp));
    for (size_t j = 0; j < k; ++j) {
      const double di = read_component(ip + j * static_cast<size_t>(isize), a.sparse.indices.componentType, false);
      if (di < 0 || di >= static_cast<double>(n))
        return error(what + ": sparse accessor " + std::to_string(index) + " names element " +
                     std::to_string(static_cast<int64_t>(di)) + " of " + std::to_string(n));
      std::memcpy(out.data() + static_cast<size_t>(di) * e, vp + j * e, e);
    }
  }
  return ok_status();
}

// Reads accessor `index` as `want` components per element (an accessor with more components,
// e.g. a VEC4 colour, is read as its first `want` when `allow_more`), sparse substitution
// included. `what` names the file and the attribute in messages.
Status read_accessor(const tinygltf::Model& model, int index, int want, bool allow_more, std::vector<double>& out,
                     const std::string& what) {
  std::vector<unsigned char> raw;
  size_t elem = 0;
  FX_RETURN_IF_ERROR(raw_elements(model, index, raw, &elem, what));  // checks the index and the type
  const tinygltf::Accessor& a = model.accessors[static_cast<size_t>(index)];
  const int comps = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(a.type));
  const int csize = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(a.componentType));
  if (comps != want && !(allow_more && comps > want))
    return error(what + ": accessor " + std::to_string(index) + " has " + std::to_string(comps) +
                 " components per element, expected " + std::to_string(want));
  const size_t n = a.count;
  out.resize(n * static_cast<size_t>(want));
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < want; ++c)
      out[i * static_cast<size_t>(want) + static_cast<size_t>(c)] =
          read_component(raw.data() + i * elem + static_cast<size_t>(c * csize), a.componentType, a.normalized);
  return ok_status();
}

bool is_unsigned_index_type(int t) {
  return t == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE || t == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ||
         t == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  for (char& c : s)
    if (c == '\n') c = ';';
  return s;
}

}  // namespace

namespace {
// The model in `bytes` (GLB told apart by its magic, a cut-off GLB named as such, images not
// decoded); `name` prefixes messages.
// An extension that neither compresses the file's data nor points at its accessors or buffer
// views: what facexfer reads as it is (integer attributes, read normalised) or keeps as it is
// (materials, texture transforms and formats, lights, metadata).
bool plain_data_extension(const std::string& name) {
  return name.rfind("KHR_materials_", 0) == 0 || name == "KHR_texture_transform" || name == "KHR_mesh_quantization" ||
         name == "KHR_lights_punctual" || name == "KHR_texture_basisu" || name == "EXT_texture_webp" ||
         name == "KHR_xmp_json_ld";
}

Status parse_model(std::string_view bytes, const std::string& name, const std::filesystem::path& base_dir,
                   tinygltf::Model& model) {
  const bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
  if (bytes.size() > std::numeric_limits<unsigned int>::max()) return error(name + ": file too large for glTF (4 GiB)");
  if (binary) {
    // tinygltf says only "Invalid glTF binary" for a cut-off file; the header's length says more.
    if (bytes.size() < 20) return error(name + ": not a valid GLB file: " + std::to_string(bytes.size()) +
                                        " bytes, shorter than the GLB header (is the file truncated?)");
    uint32_t length = 0;
    std::memcpy(&length, bytes.data() + 8, 4);
    if (length > bytes.size())
      return error(name + ": not a valid GLB file: truncated: the header says " + std::to_string(length) +
                   " bytes, the file has " + std::to_string(bytes.size()));
  }
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&keep_image_bytes, nullptr);
  std::string err, warn;
  const bool ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn,
                                                       reinterpret_cast<const unsigned char*>(bytes.data()),
                                                       static_cast<unsigned int>(bytes.size()), base_dir.string())
                         : loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(),
                                                      static_cast<unsigned int>(bytes.size()), base_dir.string());
  if (!ok)
    return error(name + ": not a valid " + (binary ? "GLB" : "glTF") + " file: " +
                 (err.empty() ? std::string("unknown reason") : trim(err)));
  // An extension the file requires changes what its data means (glTF §3.12: a loader that does
  // not know it must not load the file); plain_data_extension's are read or kept as they are. A
  // compressed mesh (Draco, meshopt) would read as zeros or as its compressed bytes.
  for (const std::string& e : model.extensionsRequired) {
    if (plain_data_extension(e)) continue;
    const bool compressed = e == "KHR_draco_mesh_compression" || e == "EXT_meshopt_compression";
    return error(name + ": requires the glTF extension " + e + ", which facexfer does not read" +
                 (compressed ? std::string(": its meshes are compressed; write them uncompressed first (Blender, for "
                                           "one, imports the file and exports it with compression off)")
                             : std::string()));
  }
  return ok_status();
}
}  // namespace

namespace {

// Triangles (indices into the primitive's own vertices) of a primitive by its mode (glTF
// §3.7.2.1); `ng` vertices; `where` names the primitive in messages.
Status primitive_triangles(const tinygltf::Model& model, const tinygltf::Primitive& prim, size_t ng,
                           const std::string& where, std::vector<int32_t>& tri) {
  std::vector<uint32_t> idx;
  if (prim.indices >= 0) {
    if (static_cast<size_t>(prim.indices) >= model.accessors.size() ||
        !is_unsigned_index_type(model.accessors[static_cast<size_t>(prim.indices)].componentType))
      return error(where + ": the indices accessor must hold unsigned integers");
    std::vector<double> tmp;
    FX_RETURN_IF_ERROR(read_accessor(model, prim.indices, 1, false, tmp, where + " indices"));
    idx.assign(tmp.begin(), tmp.end());
  } else {
    idx.resize(ng);  // non-indexed: vertices 0, 1, 2, ... in order
    std::iota(idx.begin(), idx.end(), 0u);
  }
  for (size_t i = 0; i < idx.size(); ++i)
    if (idx[i] >= ng)
      return error(where + ": index " + std::to_string(i) + " refers to vertex " + std::to_string(idx[i]) +
                   ", out of range [0, " + std::to_string(ng) + ")");
  tri.clear();
  const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    if (idx.size() % 3) return error(where + ": " + std::to_string(idx.size()) + " indices is not a whole number of triangles");
    tri.assign(idx.begin(), idx.end());
  } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
    for (size_t i = 0; i + 2 < idx.size(); ++i)
      tri.insert(tri.end(), {static_cast<int32_t>(idx[i]), static_cast<int32_t>(idx[i + 1 + i % 2]),
                             static_cast<int32_t>(idx[i + 2 - i % 2])});
  } else if (mode == TINYGLTF_MODE_TRIANGLE_FAN) {
    for (size_t i = 0; i + 2 < idx.size(); ++i)
      tri.insert(tri.end(), {static_cast<int32_t>(idx[i + 1]), static_cast<int32_t>(idx[i + 2]),
                             static_cast<int32_t>(idx[0])});
  } else {
    return error(where + " has mode " + std::to_string(mode) + " (points or lines), not triangles");
  }
  return ok_status();
}

}  // namespace

namespace {

// A mesh as a node of the scene places it: `world` takes its positions into the file's frame.
struct MeshInstance {
  int mesh = 0;
  Eigen::Matrix4d world = Eigen::Matrix4d::Identity();
  std::string node;  // the node's name, else the mesh's
};

Eigen::Matrix4d node_matrix(const tinygltf::Node& n) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  if (n.matrix.size() == 16) {
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m(r, c) = n.matrix[size_t(4 * c + r)];  // column-major
    return m;
  }
  Eigen::Affine3d a = Eigen::Affine3d::Identity();
  if (n.translation.size() == 3) a.translate(Eigen::Vector3d(n.translation[0], n.translation[1], n.translation[2]));
  if (n.rotation.size() == 4)  // x, y, z, w
    a.rotate(Eigen::Quaterniond(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]).normalized());
  if (n.scale.size() == 3) a.scale(Eigen::Vector3d(n.scale[0], n.scale[1], n.scale[2]));
  return a.matrix();
}

// The meshes of the default scene (else scene 0, else every root node), depth first in node
// order, each with its node's world transform. A skinned mesh's node transform does not apply
// (glTF §3.7.3.3): its positions are taken as they are. A file without nodes, or whose nodes
// hold no mesh: mesh 0 as it is.
std::vector<MeshInstance> mesh_instances(const tinygltf::Model& model) {
  std::vector<MeshInstance> out;
  std::vector<int> roots;
  if (!model.scenes.empty()) {
    const int sc = model.defaultScene >= 0 && size_t(model.defaultScene) < model.scenes.size() ? model.defaultScene : 0;
    roots = model.scenes[size_t(sc)].nodes;
  } else {
    std::vector<char> child(model.nodes.size(), 0);
    for (const tinygltf::Node& n : model.nodes)
      for (int c : n.children)
        if (c >= 0 && size_t(c) < child.size()) child[size_t(c)] = 1;
    for (size_t k = 0; k < model.nodes.size(); ++k)
      if (!child[k]) roots.push_back(int(k));
  }
  std::vector<char> visited(model.nodes.size(), 0);  // a node reached twice (a cycle) is read once
  auto visit = [&](auto&& self, int k, const Eigen::Matrix4d& parent) -> void {
    if (k < 0 || size_t(k) >= model.nodes.size() || visited[size_t(k)]) return;
    visited[size_t(k)] = 1;
    const tinygltf::Node& n = model.nodes[size_t(k)];
    const Eigen::Matrix4d world = parent * node_matrix(n);
    if (n.mesh >= 0 && size_t(n.mesh) < model.meshes.size()) {
      MeshInstance m;
      m.mesh = n.mesh;
      if (n.skin < 0) m.world = world;
      m.node = !n.name.empty() ? n.name : model.meshes[size_t(n.mesh)].name;
      if (m.node.empty()) m.node = "mesh " + std::to_string(n.mesh);
      out.push_back(std::move(m));
    }
    for (int c : n.children) self(self, c, world);
  };
  for (int r : roots) visit(visit, r, Eigen::Matrix4d::Identity());
  if (out.empty()) out.push_back(MeshInstance{});
  return out;
}

// A mesh's morph target names, one per target of its first primitive: extras.targetNames, else
// "target_N"; a repeated name gets "_2", "_3", ... (rig names are unique).
std::vector<std::string> unique_target_names(const tinygltf::Mesh& mesh) {
  const size_t count = mesh.primitives.empty() ? 0 : mesh.primitives[0].targets.size();
  const std::vector<std::string> names = gltf_target_names(mesh);
  const bool names_ok = !names.empty() && names.size() == count;
  std::vector<std::string> out;
  std::set<std::string> used;
  for (size_t k = 0; k < count; ++k) {
    std::string nm = names_ok ? names[k] : std::string();
    if (nm.empty()) nm = "target_" + std::to_string(k);
    for (int dup = 2; used.count(nm); ++dup) nm = (names_ok ? names[k] : "target") + "_" + std::to_string(dup);
    used.insert(nm);
    out.push_back(nm);
  }
  return out;
}

// Whether a material extension's JSON refers to a texture: an object with an "index" under a
// key ending in "Texture" (glTF's textureInfo), at any depth.
bool names_texture(const nlohmann::json& j) {
  if (j.is_array()) return std::any_of(j.begin(), j.end(), [](const nlohmann::json& e) { return names_texture(e); });
  if (!j.is_object()) return false;
  for (const auto& [k, v] : j.items()) {
    if (k.size() >= 7 && k.compare(k.size() - 7, 7, "Texture") == 0 && v.is_object() && v.contains("index")) return true;
    if (names_texture(v)) return true;
  }
  return false;
}

// The file's materials as the mesh's, converted on first use (materials_of[glTF material]),
// with the images they use. What a Material cannot hold is left out with a note: a texture read
// through another UV set than TEXCOORD_0, an image that is not PNG or JPEG or not found, and
// material or texture extensions.
class MaterialReader {
 public:
  MaterialReader(const tinygltf::Model& model, Mesh& mesh, const std::string& name, std::vector<std::string>* notes)
      : model_(model), mesh_(mesh), name_(name), notes_(notes), materials_of_(model.materials.size(), -2),
        images_of_(model.images.size(), -2) {}

  // The mesh's material for glTF material `g` (-1 for none or an index out of range).
  int32_t material(int g) {
    if (g < 0 || static_cast<size_t>(g) >= model_.materials.size()) return -1;
    int32_t& mine = materials_of_[size_t(g)];
    if (mine != -2) return mine;
    const tinygltf::Material& gm = model_.materials[size_t(g)];
    Material mat;
    mat.name = gm.name.empty() ? "material " + std::to_string(g) : gm.name;
    const std::string what = "material '" + mat.name + "'";
    const auto& pbr = gm.pbrMetallicRoughness;
    for (size_t c = 0; c < 4 && c < pbr.baseColorFactor.size(); ++c) mat.base_color[c] = static_cast<float>(pbr.baseColorFactor[c]);
    mat.metallic = static_cast<float>(pbr.metallicFactor);
    mat.roughness = static_cast<float>(pbr.roughnessFactor);
    for (size_t c = 0; c < 3 && c < gm.emissiveFactor.size(); ++c) mat.emissive[c] = static_cast<float>(gm.emissiveFactor[c]);
    mat.alpha_mode = gm.alphaMode.empty() ? "OPAQUE" : gm.alphaMode;
    mat.alpha_cutoff = static_cast<float>(gm.alphaCutoff);
    mat.double_sided = gm.doubleSided;
    mat.base_color_texture = slot(pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord, 1.0, what + "'s base colour");
    mat.metallic_roughness_texture = slot(pbr.metallicRoughnessTexture.index, pbr.metallicRoughnessTexture.texCoord,
                                          1.0, what + "'s metallic-roughness");
    mat.normal_texture = slot(gm.normalTexture.index, gm.normalTexture.texCoord, gm.normalTexture.scale, what + "'s normal map");
    mat.occlusion_texture = slot(gm.occlusionTexture.index, gm.occlusionTexture.texCoord, gm.occlusionTexture.strength,
                                 what + "'s occlusion map");
    mat.emissive_texture = slot(gm.emissiveTexture.index, gm.emissiveTexture.texCoord, 1.0, what + "'s emission map");
    // Extensions are kept as they are unless they name a texture (its index means nothing in
    // the file written later).
    nlohmann::json kept = nlohmann::json::object();
    std::string dropped;
    for (const auto& [k, v] : gm.extensions) {
      nlohmann::json j = from_value(v);
      if (names_texture(j)) dropped += (dropped.empty() ? "" : ", ") + k;
      else kept[k] = std::move(j);
    }
    if (!kept.empty()) mat.gltf_extensions = kept.dump();
    if (!dropped.empty()) note(what + ": its extensions with textures (" + dropped + ") are left out");
    mine = static_cast<int32_t>(mesh_.materials.size());
    mesh_.materials.push_back(std::move(mat));
    return mine;
  }

 private:
  TextureSlot slot(int texture, int tex_coord, double scale, const std::string& what) {
    TextureSlot s;
    s.scale = static_cast<float>(scale);
    if (texture < 0) return s;
    if (static_cast<size_t>(texture) >= model_.textures.size()) {
      note(what + " names texture " + std::to_string(texture) + ", which the file does not have: left out");
      return s;
    }
    if (tex_coord != 0) {
      note(what + " reads UV set " + std::to_string(tex_coord) + " (only TEXCOORD_0 is kept): left out");
      return s;
    }
    const tinygltf::Texture& t = model_.textures[size_t(texture)];
    if (!t.extensions.empty()) note(what + ": its texture's extensions are left out");
    if (t.source < 0 || static_cast<size_t>(t.source) >= model_.images.size()) {
      note(what + ": its texture has no PNG or JPEG source: left out");
      return s;
    }
    s.image = image(t.source, what);
    if (s.image < 0) return s;
    if (t.sampler >= 0 && static_cast<size_t>(t.sampler) < model_.samplers.size()) {
      const tinygltf::Sampler& sm = model_.samplers[size_t(t.sampler)];
      s.mag_filter = std::max(sm.magFilter, 0);
      s.min_filter = std::max(sm.minFilter, 0);
      s.wrap_s = sm.wrapS;
      s.wrap_t = sm.wrapT;
    }
    return s;
  }

  int32_t image(int g, const std::string& what) {
    int32_t& mine = images_of_[size_t(g)];
    if (mine != -2) return mine;
    const tinygltf::Image& gi = model_.images[size_t(g)];
    TextureImage ti;
    ti.bytes.assign(gi.image.begin(), gi.image.end());
    ti.mime_type = image_mime_type(ti.bytes);
    ti.name = !gi.name.empty() ? gi.name : !gi.uri.empty() && gi.uri.rfind("data:", 0) != 0 ? gi.uri
                                                                                            : "image " + std::to_string(g);
    if (ti.bytes.empty()) {
      note(what + ": its image '" + ti.name + "' could not be read: left out");
      return mine = -1;
    }
    if (ti.mime_type.empty()) {
      note(what + ": its image '" + ti.name + "' is not a PNG or JPEG: left out");
      return mine = -1;
    }
    mine = static_cast<int32_t>(mesh_.images.size());
    mesh_.images.push_back(std::move(ti));
    return mine;
  }

  void note(const std::string& s) {
    if (notes_) notes_->push_back(name_ + ": " + s);
  }

  const tinygltf::Model& model_;
  Mesh& mesh_;
  const std::string& name_;
  std::vector<std::string>* notes_;
  std::vector<int32_t> materials_of_, images_of_;  // -2: not converted yet
};

}  // namespace

Result<Rig> decode_gltf(std::string_view bytes, const std::string& name, const std::filesystem::path& base_dir,
                        const std::vector<std::string>& only, std::vector<std::string>* notes, GltfOrigin* origin) {
  tinygltf::Model model;
  FX_RETURN_IF_ERROR(parse_model(bytes, name, base_dir, model));
  if (model.meshes.empty()) return error(name + ": the file contains no mesh");

  // Every mesh the scene places (a head exported from Blender with its eyes and teeth as their
  // own objects is several meshes), each at its node's world transform, and every primitive of
  // each (an exporter writes one per material), one after the other. Primitives of one mesh
  // instance that share a POSITION accessor share their vertices (one block); each block's glTF
  // vertices follow the previous blocks' ("global" glTF vertex ids below), and so do its mesh
  // vertices (after our seam map, when the block has one). Morph targets are matched across
  // meshes by name; a mesh without one of them does not move under it.
  std::vector<MeshInstance> instances = mesh_instances(model);
  const size_t placed = instances.size();
  if (!only.empty()) {
    // Only the meshes named (by node or mesh name): a full-body character's head, say.
    auto named = [&](const MeshInstance& in, const std::string& n) {
      return in.node == n || model.meshes[size_t(in.mesh)].name == n;
    };
    for (const std::string& n : only)
      if (std::none_of(instances.begin(), instances.end(), [&](const MeshInstance& in) { return named(in, n); })) {
        std::string list;
        for (const MeshInstance& in : instances) {
          const std::string& mesh_name = model.meshes[size_t(in.mesh)].name;
          list += (list.empty() ? "" : ", ") + in.node + (mesh_name.empty() || mesh_name == in.node ? "" : " (mesh " + mesh_name + ")");
        }
        return error(name + ": no mesh named '" + n + "' (its meshes: " + list + ")");
      }
    instances.erase(std::remove_if(instances.begin(), instances.end(),
                                   [&](const MeshInstance& in) {
                                     return std::none_of(only.begin(), only.end(),
                                                         [&](const std::string& n) { return named(in, n); });
                                   }),
                    instances.end());
  }
  std::vector<std::string> target_names;  // the union, in order of first appearance
  std::vector<std::vector<std::string>> mesh_targets;
  for (const MeshInstance& in : instances) {
    mesh_targets.push_back(unique_target_names(model.meshes[size_t(in.mesh)]));
    for (const std::string& n : mesh_targets.back())
      if (std::find(target_names.begin(), target_names.end(), n) == target_names.end()) target_names.push_back(n);
  }
  const size_t num_targets = target_names.size();
  std::vector<double> P, T, C;           // per global glTF vertex: position, TEXCOORD_0, COLOR_0
  // Morph targets are read after the vertices, one target at a time (a 1M-vertex rig with 52
  // targets held at once as doubles would take 1.2 GB): per block, where its targets are.
  struct TargetBlock {
    int mesh = -1, accessor = -1;      // its mesh and POSITION accessor (GltfOrigin)
    size_t g0 = 0, ng = 0;             // its glTF vertices
    std::vector<int> position;          // per union target: the POSITION accessor, or -1 (zero)
    std::vector<int> index;             // per union target: its index in the mesh (messages)
    std::string where;
    Eigen::Matrix3d linear = Eigen::Matrix3d::Identity();  // its node's (displacements turn, not shift)
    bool moved = false;
  };
  std::vector<TargetBlock> target_blocks;
  std::vector<int32_t> src;              // global glTF vertex -> mesh vertex
  std::vector<int32_t> tri;              // global glTF vertex ids, 3 per triangle
  std::vector<std::pair<std::string, std::vector<int32_t>>> prim_triangles;  // for the groups
  Mesh materials;                        // the materials and images the primitives use
  MaterialReader material_reader(model, materials, name, notes);
  std::vector<int32_t> face_material;    // per triangle
  bool any_uv = false, any_colour = false;
  int32_t nv = 0;
  for (size_t ii = 0; ii < instances.size(); ++ii) {
    const MeshInstance& inst = instances[ii];
    const tinygltf::Mesh& gm = model.meshes[size_t(inst.mesh)];
    const std::string mesh_where = name + ": mesh " + std::to_string(inst.mesh);
    if (gm.primitives.empty()) return error(mesh_where + " has no primitives");
    const Eigen::Matrix3d linear = inst.world.topLeftCorner<3, 3>();
    const Eigen::Vector3d shift = inst.world.topRightCorner<3, 1>();
    const bool moved = !inst.world.isIdentity(0.0);
    // This mesh's targets among the union's.
    std::vector<int> slot(num_targets, -1);
    for (size_t k = 0; k < mesh_targets[ii].size(); ++k)
      slot[size_t(std::find(target_names.begin(), target_names.end(), mesh_targets[ii][k]) - target_names.begin())] =
          static_cast<int>(k);
    std::map<int, std::pair<size_t, size_t>> blocks;  // POSITION accessor -> (first glTF vertex, count)
    for (size_t pi = 0; pi < gm.primitives.size(); ++pi) {
      const tinygltf::Primitive& prim = gm.primitives[pi];
      const std::string where = mesh_where + ", primitive " + std::to_string(pi);
      auto attr = [&](const char* key) {
        auto it = prim.attributes.find(key);
        return it == prim.attributes.end() ? -1 : it->second;
      };
      if (attr("POSITION") < 0) return error(where + " has no POSITION attribute");
      if (prim.targets.size() != mesh_targets[ii].size())
        return error(where + " has " + std::to_string(prim.targets.size()) + " morph targets, primitive 0 has " +
                     std::to_string(mesh_targets[ii].size()) + " (glTF: every primitive of a mesh has the same targets)");
      auto block = blocks.find(attr("POSITION"));
      if (block == blocks.end()) {
        std::vector<double> Pb;
        FX_RETURN_IF_ERROR(read_accessor(model, attr("POSITION"), 3, false, Pb, where + " POSITION"));
        const size_t ng = Pb.size() / 3, g0 = P.size() / 3;
        if (ng == 0) return error(where + ": empty mesh (no vertices)");
        if (g0 + ng > static_cast<size_t>(std::numeric_limits<int32_t>::max())) return error(where + ": too many vertices");
        if (moved)
          for (size_t i = 0; i < ng; ++i) {
            const Eigen::Vector3d q = linear * Eigen::Vector3d(Pb[3 * i], Pb[3 * i + 1], Pb[3 * i + 2]) + shift;
            for (int c = 0; c < 3; ++c) Pb[3 * i + size_t(c)] = q[c];
          }
        P.insert(P.end(), Pb.begin(), Pb.end());
        // Our seam map (glTF vertex -> mesh vertex); without it every glTF vertex is a mesh vertex.
        int32_t nb = static_cast<int32_t>(ng);
        if (attr(kVertexAttribute) >= 0) {
          std::vector<double> tmp;
          FX_RETURN_IF_ERROR(read_accessor(model, attr(kVertexAttribute), 1, false, tmp, where + " " + kVertexAttribute));
          if (tmp.size() != ng) return error(where + ": " + kVertexAttribute + " does not have one entry per vertex");
          std::vector<char> seen(ng, 0);
          nb = 0;
          for (size_t i = 0; i < ng; ++i) {
            if (!(tmp[i] >= 0 && tmp[i] < static_cast<double>(ng)) || tmp[i] != std::floor(tmp[i]))
              return error(where + ": " + kVertexAttribute + "[" + std::to_string(i) + "] is out of range");
            const auto v = static_cast<int32_t>(tmp[i]);
            src.push_back(nv + v);
            seen[static_cast<size_t>(v)] = 1;
            nb = std::max(nb, v + 1);
          }
          for (int32_t v = 0; v < nb; ++v)
            if (!seen[static_cast<size_t>(v)])
              return error(where + ": " + kVertexAttribute + " never names vertex " + std::to_string(v));
        } else {
          for (size_t i = 0; i < ng; ++i) src.push_back(nv + static_cast<int32_t>(i));
        }
        nv += nb;
        // A vertex attribute of `n` components onto `out`; a block without it gets `fill` (beside
        // blocks with it: UVs (0, 0), colours white, glTF's default vertex colour).
        auto append_attribute = [&](const char* key, int n, bool allow_more, double fill, std::vector<double>& out,
                                    bool& any) -> Status {
          if (attr(key) < 0) {
            out.insert(out.end(), size_t(n) * ng, fill);
            return ok_status();
          }
          std::vector<double> X;
          FX_RETURN_IF_ERROR(read_accessor(model, attr(key), n, allow_more, X, where + " " + key));
          if (X.size() != size_t(n) * ng) return error(where + ": " + key + " does not have one entry per vertex");
          out.insert(out.end(), X.begin(), X.end());
          any = true;
          return ok_status();
        };
        FX_RETURN_IF_ERROR(append_attribute("TEXCOORD_0", 2, false, 0.0, T, any_uv));
        FX_RETURN_IF_ERROR(append_attribute("COLOR_0", 3, true, 1.0, C, any_colour));
        TargetBlock tb;
        tb.mesh = inst.mesh;
        tb.accessor = attr("POSITION");
        tb.g0 = g0;
        tb.ng = ng;
        tb.where = where;
        tb.linear = linear;
        tb.moved = moved;
        for (size_t u = 0; u < num_targets; ++u) {
          const int k = slot[u];  // -1: not this mesh's target
          int position = -1;
          if (k >= 0) {
            const auto it = prim.targets[size_t(k)].find("POSITION");
            if (it != prim.targets[size_t(k)].end()) position = it->second;
          }
          tb.position.push_back(position);
          tb.index.push_back(k);
        }
        target_blocks.push_back(std::move(tb));
        block = blocks.emplace(attr("POSITION"), std::make_pair(g0, ng)).first;
      }
      std::vector<int32_t> local;
      FX_RETURN_IF_ERROR(primitive_triangles(model, prim, block->second.second, where, local));
      for (int32_t& v : local) v += static_cast<int32_t>(block->second.first);
      if (moved && linear.determinant() < 0)  // a mirroring node: keep the triangles counter-clockwise
        for (size_t t = 0; t + 2 < local.size(); t += 3) std::swap(local[t + 1], local[t + 2]);
      std::string material = prim.material >= 0 && static_cast<size_t>(prim.material) < model.materials.size()
                                 ? model.materials[static_cast<size_t>(prim.material)].name
                                 : std::string();
      std::string group = instances.size() > 1 ? inst.node + (material.empty() ? "" : "/" + material) : material;
      if (group.empty()) group = "primitive " + std::to_string(pi);
      face_material.insert(face_material.end(), local.size() / 3, material_reader.material(prim.material));
      prim_triangles.emplace_back(group, local);
      tri.insert(tri.end(), local.begin(), local.end());
    }
  }
  const size_t ng = P.size() / 3;
  const auto nf = static_cast<Eigen::Index>(tri.size() / 3);

  // First glTF vertex of each mesh vertex (seam copies carry the same position and deltas).
  std::vector<int32_t> first(static_cast<size_t>(nv), -1);
  for (size_t i = 0; i < ng; ++i)
    if (first[static_cast<size_t>(src[i])] < 0) first[static_cast<size_t>(src[i])] = static_cast<int32_t>(i);
  auto merge3 = [&](const std::vector<double>& X) {
    MatrixX3f out(nv, 3);
    for (int32_t v = 0; v < nv; ++v)
      for (int c = 0; c < 3; ++c) out(v, c) = static_cast<float>(X[3 * static_cast<size_t>(first[static_cast<size_t>(v)]) + static_cast<size_t>(c)]);
    return out;
  };

  Rig rig;
  Mesh& m = rig.neutral;
  m.V = merge3(P);
  m.F.resize(nf, 3);
  for (Eigen::Index t = 0; t < nf; ++t)
    for (int c = 0; c < 3; ++c) m.F(t, c) = src[static_cast<size_t>(tri[static_cast<size_t>(3 * t + c)])];
  if (any_uv && nf > 0) {
    m.UV.resize(static_cast<Eigen::Index>(ng), 2);
    for (size_t i = 0; i < ng; ++i) {
      m.UV(static_cast<Eigen::Index>(i), 0) = static_cast<float>(T[2 * i]);
      m.UV(static_cast<Eigen::Index>(i), 1) = static_cast<float>(1.0 - T[2 * i + 1]);  // back to OBJ's v up
    }
    m.FUV = Eigen::Map<const MatrixX3i>(tri.data(), nf, 3);
  }
  if (any_colour) m.C = merge3(C);
  if (!materials.materials.empty()) {
    m.materials = std::move(materials.materials);
    m.images = std::move(materials.images);
    m.face_material = std::move(face_material);
  }
  // Several primitives: each is a group of the vertices its triangles use, named by its
  // material (else "primitive N"), so that `info` shows the parts.
  if (prim_triangles.size() > 1)
    for (auto& [group, local] : prim_triangles) {
      std::vector<int32_t> verts;
      for (int32_t g : local) verts.push_back(src[static_cast<size_t>(g)]);
      std::sort(verts.begin(), verts.end());
      verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
      m.groups.push_back({group, std::move(verts)});
    }

  // Extras: ours (what write_gltf adds: polygons and landmarks), read where the file is the one
  // mesh they were written for; they index its triangles.
  const bool one_mesh = instances.size() == 1;
  nlohmann::json extras = from_value(model.meshes[size_t(instances[0].mesh)].extras);
  const std::string where = name + ": mesh " + std::to_string(instances[0].mesh);
  const nlohmann::json* ours =
      one_mesh && extras.is_object() && extras.contains("facexfer") ? &extras["facexfer"] : nullptr;

  m.polygon_sizes.assign(static_cast<size_t>(nf), 3);
  m.face_polygon.resize(static_cast<size_t>(nf));
  std::iota(m.face_polygon.begin(), m.face_polygon.end(), 0);
  if (ours && ours->contains("polygons")) {
    const nlohmann::json& runs = (*ours)["polygons"];
    std::vector<int32_t> sizes;
    int64_t covered = 0;
    bool good = runs.is_array() && runs.size() % 2 == 0;
    for (size_t i = 0; good && i < runs.size(); i += 2) {
      good = runs[i].is_number_integer() && runs[i + 1].is_number_integer() && runs[i].get<int64_t>() >= 3 &&
             runs[i + 1].get<int64_t>() >= 0;
      if (!good) break;
      const int64_t s = runs[i].get<int64_t>(), count = runs[i + 1].get<int64_t>();
      covered += (s - 2) * count;
      if (covered > nf) break;
      sizes.insert(sizes.end(), static_cast<size_t>(count), static_cast<int32_t>(s));
    }
    if (!good || covered != nf)
      return error(where + ": extras.facexfer.polygons does not match the " + std::to_string(nf) + " triangles");
    m.polygon_sizes = std::move(sizes);
    size_t t = 0;
    for (size_t p = 0; p < m.polygon_sizes.size(); ++p)
      for (int k = 0; k < m.polygon_sizes[p] - 2; ++k) m.face_polygon[t++] = static_cast<int32_t>(p);
  }

  // Morph targets (names made unique per mesh, then matched across meshes: unique_target_names),
  // each mesh vertex taking its first glTF vertex's displacement, as merge3 does.
  for (size_t u = 0; u < num_targets; ++u) {
    MatrixX3f D = MatrixX3f::Zero(nv, 3);
    for (const TargetBlock& b : target_blocks) {
      if (b.position[u] < 0) continue;  // not this mesh's, or without POSITION: zero
      std::vector<double> X;
      FX_RETURN_IF_ERROR(read_accessor(model, b.position[u], 3, false, X, b.where + " target " + std::to_string(b.index[u])));
      if (X.size() != 3 * b.ng)
        return error(b.where + ": morph target " + std::to_string(b.index[u]) + " has " + std::to_string(X.size() / 3) +
                     " vertices, the mesh has " + std::to_string(b.ng));
      for (size_t i = 0; i < b.ng; ++i) {
        const int32_t v = src[b.g0 + i];
        if (size_t(first[size_t(v)]) != b.g0 + i) continue;
        Eigen::Vector3d q(X[3 * i], X[3 * i + 1], X[3 * i + 2]);
        if (b.moved) q = b.linear * q;  // displacements turn and scale with the mesh; they do not shift
        D.row(v) = q.cast<float>().transpose();
      }
    }
    rig.names.push_back(target_names[u]);
    rig.deltas.push_back(std::move(D));
  }

  if (ours && ours->contains("landmarks")) {
    FX_ASSIGN_OR_RETURN(rig.landmarks,
                        internal::landmarks_from_json((*ours)["landmarks"], name + ": extras.facexfer.landmarks"));
    FX_RETURN_IF_ERROR(internal::check_landmarks(rig.landmarks, m, name + ": extras.facexfer.landmarks"));
  }
  FX_RETURN_IF_ERROR(validate_rig(rig, name));
  if (origin) {
    origin->skins = static_cast<int>(model.skins.size());
    origin->left_out = static_cast<int>(placed - instances.size());
    origin->blocks.clear();
    for (const TargetBlock& b : target_blocks) {
      GltfOrigin::Block o;
      o.mesh = b.mesh;
      o.position = b.accessor;
      o.linear = b.linear;
      o.vertex.assign(src.begin() + static_cast<std::ptrdiff_t>(b.g0),
                      src.begin() + static_cast<std::ptrdiff_t>(b.g0 + b.ng));
      origin->blocks.push_back(std::move(o));
    }
  }
  return rig;
}

Result<Rig> read_gltf(const std::filesystem::path& path, const std::vector<std::string>& only,
                      std::vector<std::string>* notes, GltfOrigin* origin) {
  FX_ASSIGN_OR_RETURN(std::string bytes, read_file(path));
  return decode_gltf(bytes, path.string(), path.parent_path(), only, notes, origin);
}

Status load_gltf_model(const std::filesystem::path& path, tinygltf::Model& model) {
  FX_ASSIGN_OR_RETURN(std::string bytes, read_file(path));
  return parse_model(bytes, path.string(), path.parent_path(), model);
}

Status read_gltf_accessor(const tinygltf::Model& model, int index, int want, std::vector<double>& out,
                          const std::string& what) {
  return read_accessor(model, index, want, /*allow_more=*/false, out, what);
}

int append_gltf_buffer_view(tinygltf::Model& model, const void* bytes, size_t size, int target) {
  auto& buf = model.buffers[0].data;
  while (buf.size() % 4) buf.push_back(0);
  tinygltf::BufferView v;
  v.buffer = 0;
  v.byteOffset = buf.size();
  v.byteLength = size;
  v.target = target;
  const auto* p = static_cast<const unsigned char*>(bytes);
  buf.insert(buf.end(), p, p + size);
  model.bufferViews.push_back(v);
  return static_cast<int>(model.bufferViews.size()) - 1;
}

std::vector<std::string> gltf_target_names(const tinygltf::Mesh& mesh) {
  const nlohmann::json extras = from_value(mesh.extras);
  const nlohmann::json prim_extras = mesh.primitives.empty() ? nlohmann::json() : from_value(mesh.primitives[0].extras);
  const nlohmann::json* names = nullptr;
  if (extras.is_object() && extras.contains("targetNames")) names = &extras["targetNames"];
  else if (prim_extras.is_object() && prim_extras.contains("targetNames")) names = &prim_extras["targetNames"];
  std::vector<std::string> out;
  if (!names || !names->is_array()) return out;
  for (const nlohmann::json& n : *names) {
    if (!n.is_string()) return {};
    out.push_back(n.get<std::string>());
  }
  return out;
}

}  // namespace facexfer::io
