#include "host/io/rig.h"

#include <algorithm>
#include <atomic>
#include <map>
#include <optional>
#include <thread>

#include "host/core/file_util.h"
#include "host/io/gltf.h"
#include "host/io/obj.h"

namespace facexfer::io {

namespace fs = std::filesystem;

const char* rig_source_name(RigSource s) {
  switch (s) {
    case RigSource::kGltf: return "glTF";
    case RigSource::kObj: return "OBJ";
    case RigSource::kIctFolder: return "ICT FaceKit folder";
    case RigSource::kJeelizFolder: return "Jeeliz folder";
    case RigSource::kObjFolder: return "folder of OBJs";
  }
  return "?";
}

namespace {

int thread_count(int requested, size_t jobs) {
  int n = requested > 0 ? requested : std::min(4, static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  return std::max(1, std::min(n, static_cast<int>(jobs)));
}

// Runs job(i) for i = 0..n-1 on `threads` threads, in increasing order of i. After a job fails no
// new job starts; every job before the failed one has started, so "the first failure in order"
// is the same whatever the timing.
template <typename Job>
void run_jobs(size_t n, int threads, Job&& job) {
  std::atomic<size_t> next{0};
  std::atomic<bool> failed{false};
  auto worker = [&] {
    for (size_t i; !failed.load() && (i = next.fetch_add(1)) < n;)
      if (!job(i)) failed = true;
  };
  const int t = thread_count(threads, n);
  std::vector<std::thread> pool;
  for (int k = 1; k < t; ++k) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
}

bool all_digits(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

bool is_ict_identity(const std::string& stem) {
  return stem.rfind("identity", 0) == 0 && all_digits(stem.substr(8));
}

// morph_N / morphN -> N, else -1.
int jeeliz_morph_number(const std::string& stem) {
  if (stem.rfind("morph", 0) != 0) return -1;
  std::string rest = stem.substr(5);
  if (!rest.empty() && rest[0] == '_') rest = rest.substr(1);
  if (!all_digits(rest) || rest.size() > 6) return -1;
  return std::stoi(rest);
}

std::string lower(std::string s) {
  for (char& c : s)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return s;
}

// The first landmark sidecar that exists next to `path`, or empty.
fs::path find_sidecar(const fs::path& path, bool is_folder) {
  std::vector<fs::path> candidates;
  if (is_folder) {
    candidates.push_back(path / "landmarks.json");
  } else {
    candidates.push_back(path.parent_path() / (path.stem().string() + ".landmarks.json"));
    candidates.push_back(path.parent_path() / (path.filename().string() + ".landmarks.json"));
  }
  std::error_code ec;
  for (const auto& c : candidates)
    if (fs::is_regular_file(c, ec)) return c;
  return {};
}

}  // namespace

Result<RigFolder> scan_rig_folder(const fs::path& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return error(folder.string() + ": not a folder");
  std::map<std::string, fs::path> objs;  // stem -> path, sorted by stem
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code e2;
    if (it->is_regular_file(e2) && lower_extension(it->path()) == ".obj") objs[it->path().stem().string()] = it->path();
  }
  if (ec) return error(folder.string() + ": cannot list the folder: " + ec.message());
  if (objs.empty()) return error(folder.string() + ": the folder has no .obj files");

  RigFolder r;
  if (objs.count("generic_neutral_mesh")) {
    r.source = RigSource::kIctFolder;
    r.neutral = objs["generic_neutral_mesh"];
    for (const auto& [stem, p] : objs) {
      if (stem == "generic_neutral_mesh" || is_ict_identity(stem)) continue;
      r.names.push_back(stem);
      r.expressions.push_back(p);
    }
    if (fs::is_regular_file(folder / "vertex_indices.json", ec)) r.landmarks = folder / "vertex_indices.json";
    return r;
  }

  if (objs.count("base") && objs.size() > 1 &&
      std::all_of(objs.begin(), objs.end(),
                  [](const auto& kv) { return kv.first == "base" || jeeliz_morph_number(kv.first) >= 0; })) {
    r.source = RigSource::kJeelizFolder;
    r.neutral = objs["base"];
    std::map<int, fs::path> morphs;
    for (const auto& [stem, p] : objs) {
      if (stem == "base") continue;
      const int n = jeeliz_morph_number(stem);
      if (!morphs.emplace(n, p).second)
        return error(folder.string() + ": two files for Jeeliz morph " + std::to_string(n) + ": " +
                     morphs[n].filename().string() + " and " + p.filename().string());
    }
    for (const auto& [n, p] : morphs) {
      r.names.push_back(n <= 10 ? kJeelizMorphNames[n] : p.stem().string());
      r.expressions.push_back(p);
    }
    return r;
  }

  r.source = RigSource::kObjFolder;
  std::string neutral;
  if (objs.size() == 1) {
    neutral = objs.begin()->first;  // a mesh alone in its folder (a scan, a sculpt): no expressions
  } else if (objs.count("neutral")) {
    neutral = "neutral";
  } else if (objs.count("base")) {
    neutral = "base";
  } else {
    std::vector<std::string> c;
    for (const auto& kv : objs)
      if (lower(kv.first).find("neutral") != std::string::npos) c.push_back(kv.first);
    if (c.size() != 1) {
      std::string found;
      for (const auto& s : c) found += (found.empty() ? "" : ", ") + s + ".obj";
      return error(folder.string() + ": cannot tell which OBJ is the neutral mesh: expected neutral.obj, base.obj or "
                   "exactly one *neutral*.obj" + (c.empty() ? std::string(" (none found)") : " (found " + found + ")"));
    }
    neutral = c[0];
  }
  r.neutral = objs[neutral];
  for (const auto& [stem, p] : objs) {
    if (stem == neutral) continue;
    r.names.push_back(stem);
    r.expressions.push_back(p);
  }
  return r;
}

Result<Rig> load_obj_rig(const fs::path& neutral, const std::vector<std::string>& names,
                         const std::vector<fs::path>& expressions, int threads, std::vector<std::string>* notes) {
  if (names.size() != expressions.size())
    return error(neutral.string() + ": " + std::to_string(names.size()) + " names for " +
                 std::to_string(expressions.size()) + " expression files");
  // Job 0 parses the neutral in full while the other threads already read expressions.
  std::optional<Result<Mesh>> base;
  std::vector<std::optional<Result<MatrixX3f>>> shapes(expressions.size());
  run_jobs(expressions.size() + 1, threads, [&](size_t i) {
    if (i == 0) {
      base = read_obj(neutral, notes);
      return base->ok();
    }
    shapes[i - 1] = read_obj_positions(expressions[i - 1]);
    return shapes[i - 1]->ok();
  });
  if (!base->ok()) return base->status();
  Rig rig;
  rig.neutral = std::move(*base).value();
  const Eigen::Index nv = rig.neutral.V.rows();
  for (size_t k = 0; k < expressions.size(); ++k) {
    // A job that never ran follows a failed one (run_jobs starts jobs in order), which was
    // reported above; the check keeps a logic error from becoming a silently shorter rig.
    if (!shapes[k]) return error(expressions[k].string() + ": not read (internal error)");
    if (!shapes[k]->ok()) return shapes[k]->status();
    MatrixX3f P = std::move(*shapes[k]).value();
    if (P.rows() != nv)
      return error(expressions[k].string() + " has " + std::to_string(P.rows()) + " vertices, but the neutral " +
                   neutral.string() + " has " + std::to_string(nv) +
                   ": every expression must have the neutral's vertices, in the same order");
    P -= rig.neutral.V;
    rig.deltas.push_back(std::move(P));
    rig.names.push_back(names[k]);
    shapes[k].reset();
  }
  for (size_t k = 0; k < rig.deltas.size(); ++k)
    for (size_t j = 0; j < k; ++j)
      if (rig.names[j] == rig.names[k]) return error(expressions[k].string() + ": expression name '" + names[k] + "' is used twice");
  return rig;
}

Result<ShapeSet> load_ict_identities(const fs::path& folder, int threads) {
  std::error_code ec;
  const fs::path neutral = folder / "generic_neutral_mesh.obj";
  if (!fs::is_regular_file(neutral, ec))
    return error(folder.string() + ": not an ICT FaceKit folder (no generic_neutral_mesh.obj)");
  std::map<std::string, fs::path> ids;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec))
    if (lower_extension(it->path()) == ".obj" && is_ict_identity(it->path().stem().string()))
      ids[it->path().stem().string()] = it->path();
  if (ids.empty()) return error(folder.string() + ": no identityNNN.obj files");
  std::vector<fs::path> files = {neutral};
  ShapeSet out;
  for (const auto& [stem, p] : ids) {
    out.names.push_back(stem);
    files.push_back(p);
  }
  std::vector<std::optional<Result<MatrixX3f>>> pos(files.size());
  run_jobs(files.size(), threads, [&](size_t i) {
    pos[i] = read_obj_positions(files[i]);
    return pos[i]->ok();
  });
  for (size_t i = 0; i < files.size(); ++i) {
    if (!pos[i]) return error(files[i].string() + ": not read (internal error)");  // see load_obj_rig
    if (!pos[i]->ok()) return pos[i]->status();
  }
  const MatrixX3f& V = pos[0]->value();
  for (size_t i = 1; i < files.size(); ++i) {
    MatrixX3f P = std::move(*pos[i]).value();
    if (P.rows() != V.rows())
      return error(files[i].string() + " has " + std::to_string(P.rows()) + " vertices, but the neutral " +
                   neutral.string() + " has " + std::to_string(V.rows()));
    P -= V;
    out.deltas.push_back(std::move(P));
  }
  return out;
}

Result<Rig> load_rig(const fs::path& path, const LoadRigOptions& options, RigSource* source) {
  std::error_code ec;
  const bool is_folder = fs::is_directory(path, ec);
  if (!is_folder && !fs::exists(path, ec)) return error(path.string() + ": no such file or folder");
  Rig rig;
  fs::path builtin_landmarks;
  RigSource src;
  const std::string ext = is_folder ? std::string() : lower_extension(path);
  if (!options.meshes.empty() && ext != ".glb" && ext != ".gltf")
    return error(path.string() + ": meshes can be chosen by name in a .glb or .gltf only");
  if (options.gltf_origin) *options.gltf_origin = GltfOrigin{};
  if (is_folder) {
    FX_ASSIGN_OR_RETURN(RigFolder f, scan_rig_folder(path));
    FX_ASSIGN_OR_RETURN(rig, load_obj_rig(f.neutral, f.names, f.expressions, options.threads, options.notes));
    builtin_landmarks = f.landmarks;
    src = f.source;
  } else {
    if (ext == ".glb" || ext == ".gltf") {
      FX_ASSIGN_OR_RETURN(rig, read_gltf(path, options.meshes, options.notes, options.gltf_origin));
      src = RigSource::kGltf;
    } else if (ext == ".obj") {
      FX_ASSIGN_OR_RETURN(rig.neutral, read_obj(path, options.notes));
      src = RigSource::kObj;
    } else {
      return error(path.string() + ": unsupported input '" + ext +
                   "' (expected .glb, .gltf, .obj, or a folder of .obj files)");
    }
  }
  fs::path lm = !options.landmarks.empty() ? options.landmarks : find_sidecar(path, is_folder);
  if (lm.empty()) lm = builtin_landmarks;
  if (!lm.empty()) {
    FX_ASSIGN_OR_RETURN(rig.landmarks, read_landmarks_json(lm, rig.neutral));
  }
  FX_RETURN_IF_ERROR(validate_rig(rig, path.string()));
  if (source) *source = src;
  return rig;
}

Status save_rig(const Rig& rig, const fs::path& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".glb" || ext == ".gltf") return write_gltf(rig, path);
  if (ext == ".obj") return write_obj(rig.neutral, path);
  return error(path.string() + ": unsupported output format '" + ext + "' (use .glb, .gltf or .obj)");
}

}  // namespace facexfer::io
