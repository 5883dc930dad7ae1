// The video stage end to end: the real clip (subsampled so the suite stays fast) gives a face
// mesh, and bad videos give clear errors with nothing written.
#include "host/sfm/reconstruct.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <random>
#include <sstream>

#include "host/io/rig.h"
#include "host/mesh/adjacency.h"
#include "host/transfer/transfer_rig.h"
#include "host/sfm/factorization.h"
#include "host/sfm/landmark_model.h"
#include "host/sfm/sample_video.h"
#include "tests/common/test_data.h"

namespace facexfer::sfm {
namespace {

namespace fs = std::filesystem;

// The sample clip; a missing clip is a broken set-up, so the test fails (it does not skip).
fs::path sample_video_or_fail() {
  fs::path p = default_sample_video();
  if (!fs::exists(p)) ADD_FAILURE() << "the sample video " << p << " is missing: " << sample_video_setup_hint();
  return p;
}

// Settings the tests share: every 3rd frame, fewer flow frames than the default (speed).
ReconstructOptions test_options() {
  ReconstructOptions o;
  o.stride = 3;
  o.flow_frames = 30;
  return o;
}

int run_cli(const std::string& args, std::string* output = nullptr) {
  fs::path log = testing::temp_dir("cli-log") / "out.txt";
  std::string cmd = (testing::binary_dir() / "facexfer").string() + " " + args + " > " + log.string() + " 2>&1";
  int rc = std::system(cmd.c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  if (output) *output = ss.str();
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// One test for the whole clip: ctest runs every test in its own process, so a shared fixture would
// reconstruct the clip once per test. Runs the library once and the command line once.
TEST(SfmRealClip, FaceMeshLandmarksNoseAndStability) {
  fs::path video = sample_video_or_fail();
  ASSERT_TRUE(fs::exists(video));
  ReconstructOptions o = test_options();
  fs::path debug_dir = testing::temp_dir("real-clip-debug");
  o.debug_dir = debug_dir;
  auto rec = reconstruct(video, o);
  ASSERT_TRUE(rec.ok()) << rec.status().message();
  const Rig& rig = rec->rig;
  const auto& rep = rec->report;

  // A face mesh with the 68 landmarks as vertices.
  std::printf("%d vertices, %d triangles; reference frame %d; %d tracked of %d neutral, %d overreacted, %d no face\n",
              rep.vertices, rep.triangles, rep.reference_frame, rep.frames_tracked, rep.frames_kept,
              rep.frames_overreacted, rep.frames_no_face);
  for (size_t k = 0; k < rep.seconds.size(); ++k)
    std::printf("  %-22s %6.2f s wall %6.2f s cpu\n", rep.seconds[k].first.c_str(), rep.seconds[k].second,
                rep.cpu_seconds[k].second);
  std::printf("  %-22s %6.2f s wall %6.2f s cpu\n", "total", rep.total_seconds, rep.total_cpu_seconds);
  EXPECT_TRUE(validate_rig(rig, "reconstruction").ok());
  EXPECT_GE(rig.neutral.num_vertices(), 2000);
  EXPECT_GE(rig.neutral.num_faces(), 3500);
  EXPECT_TRUE(rig.neutral.has_colors());
  EXPECT_EQ(rig.num_shapes(), 0u);
  ASSERT_EQ(rig.landmarks.points.size(), static_cast<size_t>(kNumLandmarks));
  for (int k = 0; k < kNumLandmarks; ++k) EXPECT_EQ(rig.landmarks.points[static_cast<size_t>(k)].vertex, k);
  EXPECT_TRUE(validate_landmarks(rig.neutral, rig.landmarks, "reconstruction").ok());
  EXPECT_EQ(rep.frames_decoded, (1337 + 2) / 3);
  EXPECT_GT(rep.frames_overreacted, 0);  // the man talks in the first part of the clip
  for (const char* name : {"reference.png", "mask.png", "flow.png"}) EXPECT_TRUE(fs::exists(debug_dir / name)) << name;

  // Landmark reprojection against dlib's landmarks in the tracked frames.
  std::printf("landmark reprojection RMS %.3f px (without the jaw line %.3f px); all tracks %.3f px; head rotation up "
              "to %.1f deg\n",
              rep.landmark_rms_px, rep.landmark_rms_inner_px, rep.reprojection_rms_px, rep.max_rotation_deg);
  EXPECT_LE(rep.landmark_rms_px, 1.5);
  EXPECT_LE(rep.reprojection_rms_px, 1.5);
  EXPECT_GE(rep.max_rotation_deg, 8.0);

  // The nose in front of the eyes (the depth reflection resolved).
  const MatrixX3f& V = rig.neutral.V;
  double eyes = 0;
  for (int k = 36; k <= 47; ++k) eyes += V(k, 2);
  eyes /= 12;
  std::printf("nose tip %.2f cm in front of the eyes\n", V(30, 2) - eyes);
  EXPECT_GT(V(30, 2) - eyes, 1.0);  // a real nose is at least 1 cm proud of the eyes

  // Face-like: the landmark vertices against the mean face up to similarity. A flat or distorted
  // reconstruction is far off (RMS distance over RMS spread).
  Eigen::MatrixXd a(kNumLandmarks, 3), b(kNumLandmarks, 3);
  for (int k = 0; k < kNumLandmarks; ++k) {
    a.row(k) = V.row(k).cast<double>();
    b.row(k) = mean_face_landmarks_3d()[static_cast<size_t>(k)].cast<double>().transpose();
  }
  Eigen::MatrixXd flat = a;
  flat.col(2).setConstant(a.col(2).mean());
  double err = similarity_aligned_error(a, b), flat_err = similarity_aligned_error(flat, b);
  std::printf("landmarks vs the mean face up to similarity: %.3f relative (the same landmarks flattened: %.3f)\n", err,
              flat_err);
  EXPECT_NEAR(err, rep.landmarks_vs_mean_face, 1e-9);
  EXPECT_LT(err, 0.2);
  EXPECT_LT(err, 0.6 * flat_err);

  // The mouth is a cut along both inner lips (ReconstructOptions::mouth_opening): at the middle
  // the closed lips are a millimetre or two apart, but the way from one to the other along the
  // mesh's edges runs round a mouth corner. Before the cut, grid points beside the slit joined
  // them there.
  EXPECT_GT(rep.mouth_line_points, 0);
  const Csr nbr = vertex_neighbors(rig.neutral.F, rig.neutral.num_vertices());
  const float mouth_width = (V.row(60) - V.row(64)).norm();
  const std::vector<float> from_upper = edge_path_distances(nbr, V, {62}, 2 * mouth_width);
  const float across = (V.row(62) - V.row(66)).norm();
  std::printf("inner lips 62 / 66: %.2f mm apart, %.1f mm along the edges (mouth %.1f mm wide)\n", 10 * across,
              10 * from_upper[66], 10 * mouth_width);
  EXPECT_LT(across, 0.1f * mouth_width);
  EXPECT_GT(from_upper[66], 0.5f * mouth_width);

  // ICT FaceKit's jawOpen on this face: each lip moves with its own lip, so no triangle spans the
  // two lips' motions (the lower lip drops 40 mm, the upper 2.5 mm). Before the cut, and before
  // the mapping let a point on the slit keep to its own lip, triangles across the slit stretched
  // by 38 mm; now the largest difference, 19 mm, is at a mouth corner, where the lips move
  // together.
  {
    auto ict = io::load_rig(testing::data_path("ict-facekit"));
    ASSERT_TRUE(ict.ok()) << ict.status().message();
    transfer::TransferOptions to;
    to.shapes = {"jawOpen"};
    auto t = transfer::transfer_rig(*ict, rig, to, nullptr);
    ASSERT_TRUE(t.ok()) << t.status().message();
    const MatrixX3f& d = t->rig.deltas[0];
    double worst = 0;
    int64_t stretched = 0;
    for (Eigen::Index f = 0; f < rig.neutral.num_faces(); ++f) {
      double m = 0;
      for (int k = 0; k < 3; ++k)
        m = std::max<double>(m, (d.row(rig.neutral.F(f, k)) - d.row(rig.neutral.F(f, (k + 1) % 3))).norm());
      worst = std::max(worst, m);
      stretched += m > 1.0;
    }
    std::printf("jawOpen: largest displacement difference along a triangle edge %.1f mm; %lld triangles over 10 mm\n",
                10 * worst, static_cast<long long>(stretched));
    EXPECT_LT(worst, 2.5);  // cm: less than the two lips' difference, 37 mm
    // The mapping's own count of lip points left on the other lip (on the demo's face 0; 57
    // triangles spanned the lips before the mapping kept the slit's points to their lip).
    ASSERT_TRUE(t->mapping_built);
    EXPECT_EQ(t->mapping_report.target_lip_points_on_other_lip, 0);
  }

  // Stable: the same again through the command line (so the GLB and the report are checked too).
  fs::path dir = testing::temp_dir("real-clip-cli");
  std::string log;
  int rc = run_cli("reconstruct " + video.string() + " -o " + (dir / "face.glb").string() +
                       " --stride 3 --flow-frames 30 --quiet",
                   &log);
  ASSERT_EQ(rc, 0) << log;
  ASSERT_TRUE(fs::exists(dir / "face.report.json"));
  auto again = io::load_rig(dir / "face.glb");
  ASSERT_TRUE(again.ok()) << again.status().message();
  const Mesh& m1 = rig.neutral;
  const Mesh& m2 = again->neutral;
  ASSERT_EQ(m1.num_vertices(), m2.num_vertices());
  ASSERT_EQ(m1.num_faces(), m2.num_faces());
  EXPECT_TRUE((m1.F.array() == m2.F.array()).all());
  double max_d = (m1.V - m2.V).cwiseAbs().maxCoeff();
  std::printf("two runs: max vertex difference %.3g cm\n", max_d);
  EXPECT_LE(max_d, 1e-5);  // the pipeline is deterministic; the GLB stores the same float32
  ASSERT_EQ(again->landmarks.points.size(), static_cast<size_t>(kNumLandmarks));
  EXPECT_EQ(again->landmarks.points[30].vertex, 30);
}

// --- bad input ---------------------------------------------------------------------------------

// Writes frames as an MJPEG AVI (always available in OpenCV's FFmpeg back-end).
void write_video(const fs::path& path, const std::vector<cv::Mat>& frames) {
  cv::VideoWriter w(path.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, frames[0].size());
  ASSERT_TRUE(w.isOpened()) << path;
  for (const auto& f : frames) w.write(f);
}

std::vector<cv::Mat> sample_frames(int start, int count, int stride) {
  cv::VideoCapture cap(sample_video_or_fail().string(), cv::CAP_FFMPEG);
  std::vector<cv::Mat> out;
  cv::Mat f;
  for (int i = 0; cap.read(f) && static_cast<int>(out.size()) < count; ++i)
    if (i >= start && (i - start) % stride == 0) out.push_back(f.clone());
  return out;
}

// The CLI refuses with exit 1, a message containing `expect`, and no output files.
void expect_cli_refusal(const fs::path& video, const std::string& expect) {
  fs::path out = testing::temp_dir("refusal-" + video.stem().string()) / "face.glb";
  std::string log;
  int rc = run_cli("reconstruct " + video.string() + " -o " + out.string() + " --quiet --stride 1", &log);
  EXPECT_EQ(rc, 1) << log;
  EXPECT_NE(log.find(expect), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out.parent_path() / "face.report.json"));
  size_t entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(out.parent_path())) ++entries;
  EXPECT_EQ(entries, 0u) << "something was left in " << out.parent_path();
}

TEST(SfmBadVideo, MissingFile) {
  auto r = reconstruct("/nonexistent/video.mp4");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("no such file"), std::string::npos) << r.status().message();
}

TEST(SfmBadVideo, TextFileNamedMp4) {
  fs::path p = testing::temp_dir("text") / "notes.mp4";
  std::ofstream(p) << "this is not a video\n";
  auto r = reconstruct(p);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("not a video"), std::string::npos) << r.status().message();
  expect_cli_refusal(p, "not a video");
}

TEST(SfmBadVideo, NoFace) {
  std::mt19937 rng(1);
  std::vector<cv::Mat> frames;
  for (int i = 0; i < 12; ++i) {
    cv::Mat m(240, 320, CV_8UC3);
    cv::randu(m, cv::Scalar::all(0), cv::Scalar::all(255));
    frames.push_back(m);
  }
  fs::path p = testing::temp_dir("noise") / "noise.avi";
  write_video(p, frames);
  ReconstructOptions o;
  o.stride = 1;
  auto r = reconstruct(p, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("no face found"), std::string::npos) << r.status().message();
  expect_cli_refusal(p, "no face found");
}

TEST(SfmBadVideo, TooFewFrames) {
  fs::path p = testing::temp_dir("short") / "short.avi";
  write_video(p, sample_frames(500, 4, 10));
  ReconstructOptions o;
  o.stride = 1;
  auto r = reconstruct(p, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("too few usable frames"), std::string::npos) << r.status().message();
  expect_cli_refusal(p, "too few usable frames");
}

TEST(SfmBadVideo, TooLittleHeadMotion) {
  // One real frame, shifted about: a face, neutral, but never turning.
  std::vector<cv::Mat> base = sample_frames(60, 1, 1);
  ASSERT_EQ(base.size(), 1u);
  std::vector<cv::Mat> frames;
  for (int i = 0; i < 20; ++i) {
    cv::Mat shifted;
    cv::Matx23d T(1, 0, 3.0 * std::sin(i * 0.7), 0, 1, 2.0 * std::cos(i * 0.5));
    cv::warpAffine(base[0], shifted, T, base[0].size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    frames.push_back(shifted);
  }
  fs::path p = testing::temp_dir("still") / "still.avi";
  write_video(p, frames);
  ReconstructOptions o;
  o.stride = 1;
  auto r = reconstruct(p, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("too little head motion"), std::string::npos) << r.status().message();
  expect_cli_refusal(p, "too little head motion");
}

TEST(SfmReconstructCli, UsageErrors) {
  std::string log;
  EXPECT_EQ(run_cli("reconstruct some.mp4", &log), 2) << log;  // no -o
  EXPECT_NE(log.find("-o"), std::string::npos);
  EXPECT_EQ(run_cli("reconstruct some.mp4 -o face.png", &log), 2) << log;
  EXPECT_EQ(run_cli("reconstruct some.mp4 -o face.glb --stride x", &log), 2) << log;
  // Values out of range are usage errors too, naming the option, before any video is read.
  const std::filesystem::path out = std::filesystem::temp_directory_path() / "facexfer-range-test.glb";
  std::filesystem::remove(out);
  for (const auto& [option, name] : std::vector<std::pair<std::string, std::string>>{
           {"--late-fraction 2", "late-fraction"}, {"--stride 0", "stride"}, {"--flow-highpass -0.1", "flow-highpass"},
           {"--track-fraction nan", "track-fraction"}}) {
    EXPECT_EQ(run_cli("reconstruct missing.mp4 -o " + out.string() + " " + option, &log), 2) << option << ": " << log;
    EXPECT_NE(log.find(name), std::string::npos) << option << ": " << log;
    EXPECT_EQ(log.find("missing.mp4"), std::string::npos) << option << ": the range is checked first\n" << log;
    EXPECT_FALSE(std::filesystem::exists(out));
  }
  EXPECT_EQ(run_cli("reconstruct --help", &log), 0);
  EXPECT_NE(log.find("--debug-dir"), std::string::npos);
}

}  // namespace
}  // namespace facexfer::sfm
