#include "host/transfer/sequence.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <iterator>

#include "host/core/file_util.h"
#include "host/io/obj.h"
#include "host/transfer/arkit.h"

namespace facexfer::transfer {

namespace fs = std::filesystem;

std::string shape_key(const std::string& name) {
  std::string k;
  for (char c : name)
    if (c != '_' && c != '-' && c != ' ' && c != '.') k += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  auto ends = [&](const std::string& s) { return k.size() > s.size() && k.compare(k.size() - s.size(), s.size(), s) == 0; };
  if (ends("left")) k = k.substr(0, k.size() - 4) + "l";
  else if (ends("right")) k = k.substr(0, k.size() - 5) + "r";
  return k;
}

namespace {
std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(cur);
  for (auto& s : out) {  // trim spaces and quotes
    size_t a = s.find_first_not_of(" \t\""), b = s.find_last_not_of(" \t\"");
    s = a == std::string::npos ? "" : s.substr(a, b - a + 1);
  }
  return out;
}

// Live Link Face columns that are not shape weights (by shape_key).
bool is_not_a_shape_column(const std::string& key) {
  static const char* const kKeys[] = {"blendshapecount", "headyaw",     "headpitch",    "headroll",
                                      "lefteyeyaw",      "lefteyepitch", "lefteyeroll",  "righteyeyaw",
                                      "righteyepitch",   "righteyeroll"};
  return std::find(std::begin(kKeys), std::end(kKeys), key) != std::end(kKeys);
}

// "HH:MM:SS:FF" or "HH:MM:SS:FF.fff": whole seconds and (fractional) frames; false if malformed.
bool parse_timecode(const std::string& s, double& seconds, double& frames) {
  int h = 0, m = 0, sec = 0, used = 0;
  if (std::sscanf(s.c_str(), "%d:%d:%d:%n", &h, &m, &sec, &used) != 3 || used == 0) return false;
  if (h < 0 || m < 0 || m > 59 || sec < 0 || sec > 59) return false;
  const char* f = s.c_str() + used;
  if (!std::isdigit(static_cast<unsigned char>(*f))) return false;
  char* end = nullptr;
  errno = 0;
  frames = std::strtod(f, &end);
  if (errno || *end || !(frames >= 0)) return false;
  seconds = 3600.0 * h + 60.0 * m + sec;
  return true;
}

std::string fmt_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

std::string join_names(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& x : names) s += (s.empty() ? "" : ", ") + x;
  return s;
}

Result<WeightFrames> read_weights_csv(const fs::path& path, std::optional<double> fps) {
  const std::string what = path.string();
  if (fps && !(*fps > 0)) return error(what + ": frames per second must be > 0");
  FX_ASSIGN_OR_RETURN(std::string text, io::read_file(path));
  std::vector<std::string> lines;
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    lines.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  size_t first = 0;
  while (first < lines.size() && lines[first].find_first_not_of(" \t\r") == std::string::npos) ++first;
  if (first == lines.size()) return error(what + ": empty file, expected a header row of shape names");
  const std::string& header_line = lines[first];
  const char sep = header_line.find(',') != std::string::npos   ? ','
                   : header_line.find(';') != std::string::npos ? ';'
                   : header_line.find('\t') != std::string::npos ? '\t'
                                                                 : ',';
  std::vector<std::string> header = split(header_line, sep);
  enum class TimeColumn { kNone, kSeconds, kFrame, kTimecode } time = TimeColumn::kNone;
  const std::string h0 = shape_key(header[0]);
  if (h0 == "time" || h0 == "timestamp" || h0 == "t") time = TimeColumn::kSeconds;
  if (h0 == "frame") time = TimeColumn::kFrame;
  if (h0 == "timecode") time = TimeColumn::kTimecode;
  const size_t off = time == TimeColumn::kNone ? 0 : 1;
  WeightFrames w;
  std::vector<size_t> columns;  // the header's columns that hold weights
  std::vector<std::string> skipped;
  for (size_t c = off; c < header.size(); ++c) {
    if (header[c].empty())
      return error(what + ":" + std::to_string(first + 1) + ": column " + std::to_string(c + 1) + " has no name");
    if (is_not_a_shape_column(shape_key(header[c]))) {
      skipped.push_back(header[c]);
      continue;
    }
    w.names.push_back(header[c]);
    columns.push_back(c);
  }
  if (w.names.empty()) return error(what + ": the header names no shapes");
  std::vector<std::vector<float>> rows;
  std::vector<double> stamp_seconds, stamp_frames;  // a timecode's two parts, per row
  for (size_t i = first + 1; i < lines.size(); ++i) {
    if (lines[i].find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto fields = split(lines[i], sep);
    const std::string where = what + ":" + std::to_string(i + 1);
    if (fields.size() != header.size())
      return error(where + ": " + std::to_string(fields.size()) + " fields, the header has " +
                   std::to_string(header.size()));
    auto number = [&](size_t c, double& v) -> Status {
      char* end = nullptr;
      errno = 0;
      v = std::strtod(fields[c].c_str(), &end);
      if (fields[c].empty() || errno || *end || !std::isfinite(v))
        return error(where + ": '" + fields[c] + "' (column " + header[c] + ") is not a number");
      return ok_status();
    };
    std::vector<float> row;
    double v = 0;
    if (time == TimeColumn::kTimecode) {
      double sec = 0, fr = 0;
      if (!parse_timecode(fields[0], sec, fr))
        return error(where + ": '" + fields[0] + "' (column " + header[0] +
                     ") is not a timecode HH:MM:SS:FF or HH:MM:SS:FF.fff");
      stamp_seconds.push_back(sec);
      stamp_frames.push_back(fr);
      row.push_back(0);
    } else if (off) {
      FX_RETURN_IF_ERROR(number(0, v));
      row.push_back(static_cast<float>(v));
    }
    for (size_t c : columns) {
      FX_RETURN_IF_ERROR(number(c, v));
      row.push_back(static_cast<float>(v));
    }
    rows.push_back(std::move(row));
  }
  if (rows.empty()) return error(what + ": no frames after the header");

  double rate = fps.value_or(30.0);
  if (time == TimeColumn::kTimecode) {
    const double top = std::floor(*std::max_element(stamp_frames.begin(), stamp_frames.end()));
    char buf[200];
    if (fps) {
      if (!(top < rate))
        return error(what + ": the " + header[0] + " column counts frames up to " + std::to_string(int64_t(top)) +
                     ", more than a second holds at " + fmt_number(rate) + " fps (--fps)");
      std::snprintf(buf, sizeof buf, "times from the %s column at %g fps (--fps)", header[0].c_str(), rate);
    } else {
      // The take's rate: the smallest common rate above its largest frame number. Without a
      // second boundary in the take that is only a lower bound, and the note says so.
      static const double kRates[] = {24, 25, 30, 48, 50, 60, 100, 120};
      const double* r = std::find_if(std::begin(kRates), std::end(kRates), [&](double x) { return x > top; });
      if (r == std::end(kRates))
        return error(what + ": frame number " + std::to_string(int64_t(top)) + " in a timecode: give the frame rate (--fps)");
      rate = *r;
      const bool wrapped = std::adjacent_find(stamp_seconds.begin(), stamp_seconds.end(), std::not_equal_to<>()) !=
                           stamp_seconds.end();
      std::snprintf(buf, sizeof buf, "times from the %s column at %g fps, read off its frame numbers (up to %d)%s",
                    header[0].c_str(), rate, int(top),
                    wrapped ? "; --fps sets another rate" : ", a guess for a take under a second: --fps sets the rate");
    }
    w.notes.push_back(buf);
  }
  if (!skipped.empty())
    w.notes.push_back("left out " + std::to_string(skipped.size()) + " column" + (skipped.size() == 1 ? "" : "s") +
                      " that hold no shape weights: " + join_names(skipped));
  w.weights.resize(rows.size(), w.names.size());
  for (size_t f = 0; f < rows.size(); ++f) {
    for (size_t c = 0; c < w.names.size(); ++c) w.weights(f, c) = rows[f][c + off];
    float t = 0;
    switch (time) {
      case TimeColumn::kSeconds: t = rows[f][0]; break;
      case TimeColumn::kFrame: t = static_cast<float>(rows[f][0] / rate); break;
      case TimeColumn::kTimecode:
        t = static_cast<float>((stamp_seconds[f] - stamp_seconds[0]) + (stamp_frames[f] - stamp_frames[0]) / rate);
        break;
      case TimeColumn::kNone: t = static_cast<float>(double(f) / rate); break;
    }
    if (f && !(t > w.times.back()))
      return error(what + ": frame times must increase (row " + std::to_string(f + 1) + ")");
    w.times.push_back(t);
  }
  return w;
}

Result<Eigen::MatrixXf> weights_for(const WeightFrames& frames, const std::vector<std::string>& rig_names,
                                    const std::string& file, std::vector<std::string>* notes) {
  Eigen::MatrixXf out = Eigen::MatrixXf::Zero(frames.weights.rows(), rig_names.size());
  auto find = [&](const std::string& key) {
    return std::find_if(rig_names.begin(), rig_names.end(), [&](const std::string& n) { return shape_key(n) == key; });
  };
  std::vector<std::string> halves, left_out;
  for (size_t c = 0; c < frames.names.size(); ++c) {
    const std::string key = shape_key(frames.names[c]);
    if (auto it = find(key); it != rig_names.end()) {
      out.col(it - rig_names.begin()) += frames.weights.col(c);
      continue;
    }
    const auto l = find(key + "l"), r = find(key + "r");
    if (l != rig_names.end() && r != rig_names.end()) {
      out.col(l - rig_names.begin()) += frames.weights.col(c);
      out.col(r - rig_names.begin()) += frames.weights.col(c);
      halves.push_back(frames.names[c] + " -> " + *l + " + " + *r);
      continue;
    }
    const bool arkit = std::any_of(kArkitShapeNames.begin(), kArkitShapeNames.end(),
                                   [&](const std::string& n) { return shape_key(n) == key; });
    if (!arkit)
      return error(file + ": column '" + frames.names[c] + "' matches no transferred shape (" + join_names(rig_names) + ")");
    char buf[32];
    std::snprintf(buf, sizeof buf, " (largest weight %.3g)",
                  frames.weights.rows() ? double(frames.weights.col(c).cwiseAbs().maxCoeff()) : 0.0);
    left_out.push_back(frames.names[c] + buf);
  }
  if (notes) {
    if (!halves.empty()) notes->push_back("both halves driven by one column: " + join_names(halves));
    if (!left_out.empty())
      notes->push_back("left out ARKit shapes that no transferred shape matches: " + join_names(left_out));
  }
  return out;
}

Result<std::vector<MatrixX3f>> read_mesh_frames(const fs::path& folder, int64_t nv, std::vector<std::string>* names) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return error(folder.string() + ": not a folder of OBJ frames");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(folder, ec))
    if (e.is_regular_file() && io::lower_extension(e.path()) == ".obj") files.push_back(e.path());
  if (ec) return error(folder.string() + ": " + ec.message());
  std::sort(files.begin(), files.end());
  if (files.empty()) return error(folder.string() + ": no .obj frames in it");
  std::vector<MatrixX3f> frames;
  for (const auto& f : files) {
    FX_ASSIGN_OR_RETURN(MatrixX3f V, io::read_obj_positions(f));
    if (V.rows() != nv)
      return error(f.string() + ": " + std::to_string(V.rows()) + " vertices, the source rig has " + std::to_string(nv));
    frames.push_back(std::move(V));
    if (names) names->push_back(f.filename().string());
  }
  return frames;
}

Eigen::MatrixXf solve_frame_weights(const MatrixX3f& neutral, const std::vector<MatrixX3f>& deltas,
                                    const std::vector<MatrixX3f>& frames, std::vector<double>* residual) {
  const Eigen::Index K = static_cast<Eigen::Index>(deltas.size());
  const Eigen::Index n = neutral.size();
  Eigen::MatrixXd B(n, K);
  for (Eigen::Index k = 0; k < K; ++k) B.col(k) = Eigen::Map<const Eigen::VectorXf>(deltas[k].data(), n).cast<double>();
  Eigen::MatrixXd G = B.transpose() * B;
  const double ridge = 1e-6 * (K ? G.diagonal().maxCoeff() : 0.0);
  G.diagonal().array() += ridge;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(G);
  Eigen::MatrixXf W(frames.size(), K);
  if (residual) residual->clear();
  for (size_t f = 0; f < frames.size(); ++f) {
    const MatrixX3f d = frames[f] - neutral;
    const Eigen::VectorXd y = Eigen::Map<const Eigen::VectorXf>(d.data(), n).cast<double>();
    const Eigen::VectorXd w = K ? Eigen::VectorXd(ldlt.solve(B.transpose() * y)) : Eigen::VectorXd();
    W.row(f) = w.cast<float>().transpose();
    if (residual) {
      const Eigen::VectorXd r = (K ? Eigen::VectorXd(B * w) : Eigen::VectorXd::Zero(n)) - y;
      residual->push_back(std::sqrt(r.squaredNorm() / std::max<double>(1, double(neutral.rows()))));
    }
  }
  return W;
}

Status write_obj_sequence(const Mesh& mesh, const std::vector<MatrixX3f>& frame_deltas, const fs::path& folder,
                          const std::string& stem) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) return error(folder.string() + ": cannot create the folder: " + ec.message());
  Mesh m = mesh;
  // One material library (and its images) for all the frames.
  std::string library;
  if (mesh.has_materials()) {
    FX_ASSIGN_OR_RETURN(library, io::write_obj_materials(mesh, folder, stem));
  }
  for (size_t f = 0; f < frame_deltas.size(); ++f) {
    if (frame_deltas[f].rows() != mesh.num_vertices())
      return error("frame " + std::to_string(f) + " has " + std::to_string(frame_deltas[f].rows()) + " rows");
    m.V = mesh.V + frame_deltas[f];
    char name[64];
    std::snprintf(name, sizeof name, "_%05zu.obj", f);
    FX_RETURN_IF_ERROR(io::write_file_atomically(folder / (stem + name), io::format_obj(m, library)));
  }
  return ok_status();
}

}  // namespace facexfer::transfer
