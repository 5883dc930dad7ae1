// `facexfer landmarks` end to end (render + dlib + lift), run as the user runs it:
//  - on ICT FaceKit it lands near the known landmark vertices (vertex_indices.json);
//  - a face turned to another axis is found in another view, with the same landmarks;
//  - on a mesh with no human face (the Jeeliz fox, a sphere) it fails clearly, writes nothing;
//  - the committed sidecars in tests/data/landmarks still match a fresh run (cannot go stale).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "host/io/landmarks_json.h"
#include "host/io/obj.h"
#include "tests/common/test_data.h"

namespace facexfer {
namespace {

struct RunResult {
  int exit_code = -1;
  std::string output;  // stdout + stderr
};

RunResult run_facexfer(const std::string& arguments) {
  const std::string cmd = (testing::binary_dir() / "facexfer").string() + " " + arguments + " 2>&1";
  RunResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  // ctest sets FACEXFER_VALIDATION=1, so the CLI runs with the validation layer on and prints
  // every message it reports.
  EXPECT_EQ(r.output.find("Vulkan validation:"), std::string::npos) << r.output;
  return r;
}

std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

struct Group {
  const char* name;
  int first, last;
};
constexpr Group kGroups[] = {{"jaw", 0, 16}, {"brows", 17, 26}, {"nose", 27, 35}, {"eyes", 36, 47}, {"lips", 48, 67}};

// Per-landmark distances between two landmark sets of one mesh, mesh units.
std::vector<double> distances(const Mesh& mesh, const Landmarks& a, const Landmarks& b) {
  const MatrixX3f pa = landmark_positions(mesh, a), pb = landmark_positions(mesh, b);
  std::vector<double> d(kNumLandmarks);
  for (int i = 0; i < kNumLandmarks; ++i) d[i] = (pa.row(i) - pb.row(i)).cast<double>().norm();
  return d;
}

double mean_of(const std::vector<double>& d, int first, int last) {
  double s = 0;
  for (int i = first; i <= last; ++i) s += d[i];
  return s / (last - first + 1);
}
double max_of(const std::vector<double>& d, int first, int last) {
  double m = 0;
  for (int i = first; i <= last; ++i) m = std::max(m, d[i]);
  return m;
}

TEST(LandmarksCommand, IctFaceKitNearItsKnownLandmarks) {
  const auto mesh_path = testing::data_path("ict-facekit/generic_neutral_mesh.obj");
  const auto out = testing::temp_dir("landmarks-ict") / "ict.landmarks.json";
  const RunResult r = run_facexfer("landmarks " + quoted(mesh_path) + " -o " + quoted(out));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto mesh = io::read_obj(mesh_path);
  ASSERT_TRUE(mesh.ok());
  auto found = io::read_landmarks_json(out, *mesh);
  ASSERT_TRUE(found.ok()) << found.status().message();
  auto truth = io::read_landmarks_json(testing::data_path("ict-facekit/vertex_indices.json"), *mesh);
  ASSERT_TRUE(truth.ok());
  const std::vector<double> d = distances(*mesh, *found, *truth);  // cm
  for (const Group& g : kGroups) {
    std::printf("ICT %-6s mean %5.2f mm  max %5.2f mm\n", g.name, 10 * mean_of(d, g.first, g.last),
                10 * max_of(d, g.first, g.last));
  }
  std::printf("ICT non-jaw mean %5.2f mm  max %5.2f mm\n", 10 * mean_of(d, 17, 67), 10 * max_of(d, 17, 67));
  // Measured on lavapipe (tests/data/landmarks/README.md): non-jaw mean 3.35 mm, max 9.40 mm
  // (brows), jaw mean 10.9 mm. The bounds leave 20-40 % room for another driver's rasteriser.
  EXPECT_LT(mean_of(d, 17, 67), 0.40) << "non-jaw mean, cm";
  EXPECT_LT(max_of(d, 17, 67), 1.2) << "non-jaw max, cm";
  EXPECT_LT(mean_of(d, 0, 16), 1.5) << "jaw mean, cm (silhouette points)";
}

// A face that does not look along +Z with Y up (here Lee Perry-Smith turned to Z up, looking
// along -Y: Blender's convention) is found in another view when neither --front nor --up is
// given, with the same landmarks as on the upright mesh: the view of the mesh is the same. Given
// --front/--up, only that view is tried.
TEST(LandmarksCommand, AFaceLookingAnotherWayIsFoundInAnotherView) {
  const auto dir = testing::temp_dir("landmarks-turned");
  const auto upright_path = testing::data_path("lee-perry-smith/LeePerrySmith.obj");
  auto upright = io::read_obj(upright_path);
  ASSERT_TRUE(upright.ok()) << upright.status().message();
  Mesh turned = *upright;
  Eigen::Matrix3f R;  // +Z -> -Y, +Y -> +Z
  R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  turned.V = upright->V * R.transpose();
  const auto turned_path = dir / "turned.obj";
  ASSERT_TRUE(io::write_obj(turned, turned_path).ok());

  const RunResult a = run_facexfer("landmarks " + quoted(upright_path) + " -o " + quoted(dir / "upright.json"));
  ASSERT_EQ(a.exit_code, 0) << a.output;
  EXPECT_EQ(a.output.find("default view"), std::string::npos) << a.output;  // found in the first
  const RunResult b = run_facexfer("landmarks " + quoted(turned_path) + " -o " + quoted(dir / "turned.json"));
  ASSERT_EQ(b.exit_code, 0) << b.output;
  EXPECT_NE(b.output.find("--front 0,-1,0 --up 0,0,1"), std::string::npos) << b.output;
  auto la = io::read_landmarks_json(dir / "upright.json", *upright);
  auto lb = io::read_landmarks_json(dir / "turned.json", turned);
  ASSERT_TRUE(la.ok() && lb.ok());
  const MatrixX3f pa = landmark_positions(*upright, *la), pb = landmark_positions(turned, *lb) * R;  // turned back
  const Bounds box = bounds(upright->V);
  double worst = 0;
  for (int i = 0; i < kNumLandmarks; ++i) worst = std::max(worst, double((pa.row(i) - pb.row(i)).norm()));
  std::printf("turned vs upright: worst landmark %.3g (mesh units; the head is %.3g across)\n", worst,
              (box.max - box.min).norm());
  EXPECT_LE(worst, 0.005 * (box.max - box.min).norm());  // a fraction of a pixel

  const RunResult c = run_facexfer("landmarks " + quoted(turned_path) + " -o " + quoted(dir / "fixed.json") +
                                   " --front 0,0,1 --up 0,1,0 --size 512");
  EXPECT_EQ(c.exit_code, 1) << c.output;
  EXPECT_NE(c.output.find("no face found"), std::string::npos) << c.output;
  EXPECT_EQ(c.output.find("other views"), std::string::npos) << c.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "fixed.json"));
}

TEST(LandmarksCommand, NoFaceIsAClearErrorAndWritesNothing) {
  const auto dir = testing::temp_dir("landmarks-noface");
  // The Jeeliz fox: an animal face, dlib finds none.
  {
    const auto out = dir / "fox.landmarks.json";
    const RunResult r = run_facexfer("landmarks " + quoted(testing::data_path("jeeliz-fox/base.obj")) + " -o " +
                                     quoted(out) + " --size 512");
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("no face found"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("by hand"), std::string::npos) << r.output;
    EXPECT_FALSE(std::filesystem::exists(out));
  }
  // A sphere.
  {
    Mesh s;
    const int rings = 24, segs = 48;
    s.V.resize(rings * segs, 3);
    for (int i = 0; i < rings; ++i)
      for (int j = 0; j < segs; ++j) {
        const float th = 3.14159265f * (i + 0.5f) / rings, ph = 2 * 3.14159265f * j / segs;
        s.V.row(i * segs + j) << std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph);
      }
    std::vector<std::array<int, 3>> f;
    for (int i = 0; i + 1 < rings; ++i)
      for (int j = 0; j < segs; ++j) {
        const int a = i * segs + j, b = i * segs + (j + 1) % segs, c = a + segs, d = b + segs;
        f.push_back({a, c, b});
        f.push_back({b, c, d});
      }
    s.F.resize(static_cast<Eigen::Index>(f.size()), 3);
    for (size_t t = 0; t < f.size(); ++t) s.F.row(static_cast<Eigen::Index>(t)) << f[t][0], f[t][1], f[t][2];
    for (size_t t = 0; t < f.size(); ++t) {
      s.face_polygon.push_back(static_cast<int32_t>(t));
      s.polygon_sizes.push_back(3);
    }
    const auto obj = dir / "sphere.obj";
    ASSERT_TRUE(io::write_obj(s, obj).ok());
    const auto out = dir / "sphere.landmarks.json";
    const RunResult r = run_facexfer("landmarks " + quoted(obj) + " -o " + quoted(out) + " --size 256");
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("no face found"), std::string::npos) << r.output;
    EXPECT_FALSE(std::filesystem::exists(out));
  }
}

// Hand-placed points (--points) that do not fit: a clear message naming the file, exit 1,
// nothing written.
TEST(LandmarksCommand, BadHandPointsAreClearErrors) {
  const auto dir = testing::temp_dir("landmarks-points");
  const auto mesh = quoted(testing::data_path("jeeliz-fox/base.obj"));
  struct Case {
    const char* name;
    std::string json;
    const char* says;
  };
  std::string pts67 = "[";
  for (int i = 0; i < 67; ++i) pts67 += std::string(i ? "," : "") + "[300,300]";
  pts67 += "]";
  const Case cases[] = {
      {"size.json", "{\"size\": 512, \"points\": " + pts67 + "}", "give --size 512"},
      {"count.json", "{\"size\": 800, \"points\": " + pts67 + "}", "68 [x, y] pairs"},
      {"outside.json", "{\"size\": 800, \"points\": " + pts67.substr(0, pts67.size() - 1) + ",[900,10]]}",
       "outside the 800 px render"},
      {"broken.json", "{\"size\": 800, \"points\": [", "not a JSON object"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const auto in = dir / c.name;
    std::ofstream(in) << c.json;
    const auto out = dir / (std::string(c.name) + ".landmarks.json");
    const RunResult r =
        run_facexfer("landmarks " + mesh + " -o " + quoted(out) + " --size 800 --points " + quoted(in));
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find(in.string()), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.says), std::string::npos) << r.output;
    EXPECT_FALSE(std::filesystem::exists(out));
  }
}

// The committed sidecars, each with the options it was made with (tests/data/landmarks/README.md).
struct Sidecar {
  const char* file;
  const char* mesh;
  const char* options;
};
constexpr Sidecar kSidecars[] = {
    {"jeeliz-boy.landmarks.json", "jeeliz-boy/base.obj", ""},
    {"mediapipe.landmarks.json", "mediapipe/canonical_face_model.obj", ""},
    {"lee-perry-smith.landmarks.json", "lee-perry-smith/LeePerrySmith.obj", "--texture @lee-perry-smith/Map-COL.jpg"},
    {"lee-perry-smith.untextured.landmarks.json", "lee-perry-smith/LeePerrySmith.obj", ""},
    // No dlib face: its 68 points were placed by hand on the 800 px front render.
    {"jeeliz-fox.landmarks.json", "jeeliz-fox/base.obj",
     "--size 800 --points ^tests/data/landmarks/jeeliz-fox.points.json --texture @jeeliz-fox/diffuse_fox.jpg"},
};

TEST(LandmarksCommand, CommittedSidecarsMatchAFreshRun) {
  const auto dir = testing::temp_dir("landmarks-sidecars");
  for (const Sidecar& s : kSidecars) {
    SCOPED_TRACE(s.file);
    // @rel: a path under the shared data; ^rel: a path in the source tree.
    std::string options;
    std::istringstream words(s.options);
    for (std::string w; words >> w;) {
      if (w[0] == '@') w = quoted(testing::data_path(w.substr(1)));
      if (w[0] == '^') w = quoted(testing::source_dir() / w.substr(1));
      options += " " + w;
    }
    const auto mesh_path = testing::data_path(s.mesh);
    const auto out = dir / s.file;
    const RunResult r = run_facexfer("landmarks " + quoted(mesh_path) + " -o " + quoted(out) + " " + options);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    auto mesh = io::read_obj(mesh_path);
    ASSERT_TRUE(mesh.ok());
    auto fresh = io::read_landmarks_json(out, *mesh);
    ASSERT_TRUE(fresh.ok()) << fresh.status().message();
    auto committed = io::read_landmarks_json(testing::source_dir() / "tests/data/landmarks" / s.file, *mesh);
    ASSERT_TRUE(committed.ok()) << committed.status().message();
    // Tolerance: 0.5 % of the mesh's size (a fraction of a pixel at the default 1024 px; the
    // run is deterministic on one driver, this leaves room for another driver's rasteriser).
    const Bounds b = bounds(mesh->V);
    const double tol = 0.005 * (b.max - b.min).norm();
    const std::vector<double> d = distances(*mesh, *fresh, *committed);
    const double worst = max_of(d, 0, kNumLandmarks - 1);
    std::printf("%s: fresh vs committed max %.4g (tolerance %.4g, mesh units)\n", s.file, worst, tol);
    EXPECT_LE(worst, tol);
  }
}

}  // namespace
}  // namespace facexfer
