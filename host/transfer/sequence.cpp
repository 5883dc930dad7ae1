#include "host/transfer/sequence.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "host/core/file_util.h"
#include "host/io/obj.h"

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
}  // namespace

Result<WeightFrames> read_weights_csv(const fs::path& path, double fps) {
  const std::string what = path.string();
  if (!(fps > 0)) return error(what + ": frames per second must be > 0");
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
  int time_col = -1;
  bool frame_col = false;
  const std::string h0 = shape_key(header[0]);
  if (h0 == "time" || h0 == "timestamp" || h0 == "t") time_col = 0;
  if (h0 == "frame") frame_col = true;
  WeightFrames w;
  for (size_t c = (time_col >= 0 || frame_col) ? 1 : 0; c < header.size(); ++c) {
    if (header[c].empty())
      return error(what + ":" + std::to_string(first + 1) + ": column " + std::to_string(c + 1) + " has no name");
    w.names.push_back(header[c]);
  }
  if (w.names.empty()) return error(what + ": the header names no shapes");
  std::vector<std::vector<float>> rows;
  for (size_t i = first + 1; i < lines.size(); ++i) {
    if (lines[i].find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto fields = split(lines[i], sep);
    const std::string where = what + ":" + std::to_string(i + 1);
    if (fields.size() != header.size())
      return error(where + ": " + std::to_string(fields.size()) + " fields, the header has " +
                   std::to_string(header.size()));
    std::vector<float> row;
    for (size_t c = 0; c < fields.size(); ++c) {
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(fields[c].c_str(), &end);
      if (fields[c].empty() || errno || *end || !std::isfinite(v))
        return error(where + ": '" + fields[c] + "' (column " + header[c] + ") is not a number");
      row.push_back(static_cast<float>(v));
    }
    rows.push_back(std::move(row));
  }
  if (rows.empty()) return error(what + ": no frames after the header");
  const size_t off = (time_col >= 0 || frame_col) ? 1 : 0;
  w.weights.resize(rows.size(), w.names.size());
  for (size_t f = 0; f < rows.size(); ++f) {
    for (size_t c = 0; c < w.names.size(); ++c) w.weights(f, c) = rows[f][c + off];
    const float t = time_col >= 0 ? rows[f][0] : static_cast<float>((frame_col ? rows[f][0] : double(f)) / fps);
    if (f && !(t > w.times.back()))
      return error(what + ": frame times must increase (row " + std::to_string(f + 1) + ")");
    w.times.push_back(t);
  }
  return w;
}

Result<Eigen::MatrixXf> weights_for(const WeightFrames& frames, const std::vector<std::string>& rig_names,
                                    const std::string& file) {
  Eigen::MatrixXf out = Eigen::MatrixXf::Zero(frames.weights.rows(), rig_names.size());
  for (size_t c = 0; c < frames.names.size(); ++c) {
    const std::string key = shape_key(frames.names[c]);
    auto it = std::find_if(rig_names.begin(), rig_names.end(), [&](const std::string& n) { return shape_key(n) == key; });
    if (it == rig_names.end()) {
      std::string list;
      for (const auto& n : rig_names) list += (list.empty() ? "" : ", ") + n;
      return error(file + ": column '" + frames.names[c] + "' matches no transferred shape (" + list + ")");
    }
    out.col(it - rig_names.begin()) += frames.weights.col(c);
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
  for (size_t f = 0; f < frame_deltas.size(); ++f) {
    if (frame_deltas[f].rows() != mesh.num_vertices())
      return error("frame " + std::to_string(f) + " has " + std::to_string(frame_deltas[f].rows()) + " rows");
    m.V = mesh.V + frame_deltas[f];
    char name[64];
    std::snprintf(name, sizeof name, "_%05zu.obj", f);
    FX_RETURN_IF_ERROR(io::write_obj(m, folder / (stem + name)));
  }
  return ok_status();
}

}  // namespace facexfer::transfer
