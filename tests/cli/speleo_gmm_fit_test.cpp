// speleo-gmm fit, score and demo, run as a subprocess and checked against independent oracles.
#include <cmath>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli_oracles.hpp"
#include "speleo/io/ply_writer.hpp"
#include "speleo/io/png_depth.hpp"
#include "test_env.hpp"

namespace speleo::cli_test {
namespace {

constexpr double kSameLikelihood = 1e-6;  // relative: the report against the naive sum from MAP.json
constexpr double kPrinted = 1e-6;         // absolute: score prints six decimals

std::size_t paper_bytes(std::size_t k) {
  return 40 * k + 28;
}
std::size_t compact_bytes(std::size_t k) {
  return 68 + 17 * k;
}

std::string str(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// Checks what every successful fit must satisfy: the schema, the report fields and their relations, and
/// the report's likelihood against the naive sum over @p points. Returns the map.
MapFile check_fit(const std::filesystem::path& map_path, const std::filesystem::path& report_path,
                  const std::vector<Eigen::Vector3f>& points, double tolerance = kSameLikelihood) {
  const MapFile map = load_map_checked(map_path);
  const nlohmann::json report = load_report_checked(report_path);
  EXPECT_EQ(report.value("points", std::size_t{0}), points.size());
  EXPECT_EQ(map.support, points.size());
  EXPECT_EQ(map.pose, std::vector<double>(6, 0.0)) << "a single frame is fitted in its own optical frame";
  const std::size_t k = map.components.size();
  EXPECT_EQ(report.value("components", std::size_t{0}), k);
  EXPECT_EQ(report.value("bytes_paper", std::size_t{0}), paper_bytes(k));
  EXPECT_EQ(report.value("bytes_compact", std::size_t{0}), compact_bytes(k));
  EXPECT_GE(report.value("iterations", 0), 1);
  double total = 0.0;
  for (const auto& g : map.components) {
    EXPECT_GE(g.weight, 0.0);
    total += g.weight;
  }
  EXPECT_NEAR(total, 1.0, 1e-3);
  const double reported = report.value("mean_log_likelihood", std::nan(""));
  const double naive = naive_mean_log_likelihood(map, points);
  EXPECT_NEAR(reported, naive, tolerance * std::abs(naive))
      << "REPORT.json's mean_log_likelihood differs from the naive sum over the input's valid points";
  return map;
}

/// K = 100 was asked for: the fitter may drop collapsed components (the report says how many), and the byte
/// counts follow the components kept: 4028 paper bytes and 1768 compact bytes when none is dropped.
void expect_hundred_components_requested(const MapFile& map, const nlohmann::json& report) {
  const std::size_t k = map.components.size();
  const std::size_t dropped = report.value("dropped", std::size_t{0});
  EXPECT_EQ(k + dropped, 100u) << report.dump();
  EXPECT_GE(k, 95u) << "most of the 100 components survive the fit: " << report.dump();
  EXPECT_EQ(report.value("bytes_paper", std::size_t{0}), 40 * k + 28);
  if (k == 100) {
    EXPECT_EQ(report.value("bytes_paper", std::size_t{0}), 4028u);
  }
  EXPECT_EQ(report.value("bytes_compact", std::size_t{0}), 68 + 17 * k);
  EXPECT_LE(report.value("bytes_compact", std::size_t{0}), 2100u);
}

void expect_score_prints(const std::filesystem::path& map, const std::vector<std::string>& input_args,
                         double expected) {
  std::vector<std::string> args{"score", map.string()};
  args.insert(args.end(), input_args.begin(), input_args.end());
  const CliRun run = run_gmm(args);
  ASSERT_EQ(run.exit_code, 0) << run.transcript();
  EXPECT_NEAR(printed_number(run), expected, kPrinted) << run.transcript();
}

// ---------------------------------------------------------------------------------------------------------
// The real Kinect frame (../shared/data/scans/pcl_office1.pcd), decoded by the test's own PCD/LZF reader.

struct RealFrame {
  test::ScratchDir dir;
  RawCloud full;                           // 640x480 as stored
  std::vector<Eigen::Vector3f> decimated;  // every second pixel in u and v: 320x240, NaNs kept
  std::filesystem::path ply;               // the decimation, written with io::write_ply
  std::filesystem::path map, report;       // fit --components 100 on it
  CliRun fit;
};

const RealFrame& real_frame(const std::filesystem::path& pcd) {
  static std::unique_ptr<RealFrame> frame;
  if (frame) return *frame;
  frame = std::make_unique<RealFrame>();
  frame->full = read_compressed_pcd(pcd);
  for (int v = 0; v < frame->full.height; v += 2) {
    for (int u = 0; u < frame->full.width; u += 2) {
      frame->decimated.push_back(frame->full.points[static_cast<std::size_t>(v) * frame->full.width + u]);
    }
  }
  frame->ply = frame->dir / "office1_320x240.ply";
  io::write_ply(frame->ply, frame->decimated);
  frame->map = frame->dir / "MAP.json";
  frame->report = frame->dir / "REPORT.json";
  frame->fit = run_gmm({"fit", frame->ply.string(), "--components", "100", "--output", frame->map.string(),
                        "--report", frame->report.string()});
  return *frame;
}

TEST(SpeleoGmmRealFrame, TheTestsOwnDecodingOfTheKinectFrameIsSane) {
  SPELEO_REQUIRE_DATA(pcd, "scans/pcl_office1.pcd");
  const RealFrame& f = real_frame(pcd);
  EXPECT_EQ(f.full.width, 640);
  EXPECT_EQ(f.full.height, 480);
  EXPECT_EQ(f.decimated.size(), 320u * 240u);
  const std::size_t finite = count_finite(f.full.points);
  EXPECT_GT(finite, 200'000u);
  EXPECT_LT(finite, 307'200u);
  for (const auto& p : finite_only(f.decimated)) {
    ASSERT_GT(p.z(), 0.3f);
    ASSERT_LT(p.z(), 10.0f);
  }
}

TEST(SpeleoGmmRealFrame, FitWithHundredComponentsWritesTheMapSchemaAndAReportTheNaiveSumAgreesWith) {
  SPELEO_REQUIRE_DATA(pcd, "scans/pcl_office1.pcd");
  const RealFrame& f = real_frame(pcd);
  ASSERT_EQ(f.fit.exit_code, 0) << f.fit.transcript();
  const std::vector<Eigen::Vector3f> valid = finite_only(f.decimated);
  const MapFile map = check_fit(f.map, f.report, valid);
  expect_hundred_components_requested(map, load_json(f.report));
}

TEST(SpeleoGmmRealFrame, ScoreOfTheFittedMapPrintsTheReportedLikelihood) {
  SPELEO_REQUIRE_DATA(pcd, "scans/pcl_office1.pcd");
  const RealFrame& f = real_frame(pcd);
  ASSERT_EQ(f.fit.exit_code, 0) << f.fit.transcript();
  expect_score_prints(f.map, {f.ply.string()}, load_json(f.report)["mean_log_likelihood"].get<double>());
}

TEST(SpeleoGmmRealFrame, EncodedMapHas68Plus17KBytesAndItsDecodingScoresWithinTwoHundredthsOfANat) {
  SPELEO_REQUIRE_DATA(pcd, "scans/pcl_office1.pcd");
  const RealFrame& f = real_frame(pcd);
  ASSERT_EQ(f.fit.exit_code, 0) << f.fit.transcript();
  const auto sgmm = f.dir / "MAP.sgmm";
  const CliRun enc = run_gmm({"encode", f.map.string(), "--output", sgmm.string()});
  ASSERT_EQ(enc.exit_code, 0) << enc.transcript();
  const MapFile original = load_map_checked(f.map);
  const std::size_t k = original.components.size();
  EXPECT_EQ(std::filesystem::file_size(sgmm), compact_bytes(k));
  EXPECT_EQ(std::filesystem::file_size(sgmm), load_json(f.report)["bytes_compact"].get<std::size_t>());

  const auto back = f.dir / "DECODED.json";
  const CliRun dec = run_gmm({"decode", sgmm.string(), "--output", back.string()});
  ASSERT_EQ(dec.exit_code, 0) << dec.transcript();
  const MapFile decoded = load_map_checked(back);
  EXPECT_EQ(decoded.components.size(), k);
  EXPECT_EQ(decoded.support, original.support);
  const std::vector<Eigen::Vector3f> valid = finite_only(f.decimated);
  const double before = naive_mean_log_likelihood(original, valid);
  const double after = naive_mean_log_likelihood(decoded, valid);
  EXPECT_GT(after, before - 0.02) << "the compact form costs too much likelihood";
  EXPECT_LT(std::abs(after - before), 0.02);
  expect_score_prints(back, {f.ply.string()}, after);
}

TEST(SpeleoGmmRealFrame, FitOnTheFullResolutionPcdCountsEveryFinitePoint) {
  SPELEO_REQUIRE_DATA(pcd, "scans/pcl_office1.pcd");
  const RealFrame& f = real_frame(pcd);
  test::ScratchDir dir;
  const CliRun run = run_gmm({"fit", pcd.string(), "--components", "20", "--output",
                              (dir / "M.json").string(), "--report", (dir / "R.json").string()});
  ASSERT_EQ(run.exit_code, 0) << run.transcript();
  const MapFile map = check_fit(dir / "M.json", dir / "R.json", finite_only(f.full.points));
  EXPECT_EQ(map.components.size(), 20u);
}

// ---------------------------------------------------------------------------------------------------------
// Synthetic clouds: a noisy room corner (three planes) with a few no-return (NaN) points.

std::vector<Eigen::Vector3f> room_corner(std::size_t n, std::uint64_t seed, std::size_t nans) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 2.0f);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  std::vector<Eigen::Vector3f> pts;
  for (std::size_t i = 0; i < n; ++i) {
    const float a = u(rng), b = u(rng);
    switch (i % 3) {
      case 0:
        pts.emplace_back(a, b, 3.0f + noise(rng));
        break;
      case 1:
        pts.emplace_back(noise(rng), a, 1.0f + b);
        break;
      default:
        pts.emplace_back(a, 2.0f + noise(rng), 1.0f + b);
    }
    if (nans > 0 && i % (n / nans) == 0) {
      const float nan = std::numeric_limits<float>::quiet_NaN();
      pts.emplace_back(nan, nan, nan);
    }
  }
  return pts;
}

TEST(SpeleoGmmCloudInput, FitOnAPlyCountsItsFinitePointsAndReportsTheNaiveLikelihood) {
  test::ScratchDir dir;
  const auto cloud = room_corner(6000, 3, 40);
  ASSERT_EQ(count_finite(cloud), 6000u);
  io::write_ply(dir / "corner.ply", cloud);
  const CliRun run = run_gmm({"fit", (dir / "corner.ply").string(), "--components", "12", "--output",
                              (dir / "M.json").string(), "--report", (dir / "R.json").string()});
  ASSERT_EQ(run.exit_code, 0) << run.transcript();
  check_fit(dir / "M.json", dir / "R.json", finite_only(cloud));
  expect_score_prints(dir / "M.json", {(dir / "corner.ply").string()},
                      load_json(dir / "R.json")["mean_log_likelihood"].get<double>());
}

TEST(SpeleoGmmCloudInput, FitOnAsciiAndBinaryPcdsOfTheSameCloudCountsItsFinitePoints) {
  test::ScratchDir dir;
  const auto cloud = room_corner(4500, 5, 30);
  write_pcd(dir / "ascii.pcd", cloud, false);
  write_pcd(dir / "binary.pcd", cloud, true);
  for (const char* name : {"ascii", "binary"}) {
    SCOPED_TRACE(name);
    const auto input = dir / (std::string(name) + ".pcd");
    const auto map = dir / (std::string(name) + ".json");
    const auto report = dir / (std::string(name) + "-report.json");
    const CliRun run = run_gmm(
        {"fit", input.string(), "--components", "9", "--output", map.string(), "--report", report.string()});
    ASSERT_EQ(run.exit_code, 0) << run.transcript();
    // The ASCII file holds the floats as 9 significant digits, which read back to the same floats.
    check_fit(map, report, finite_only(cloud));
  }
}

TEST(SpeleoGmmCloudInput, MaxRangeOnACloudKeepsOnlyPointsWithinThatDistanceOfTheViewpoint) {
  test::ScratchDir dir;
  const auto cloud = room_corner(3000, 7, 0);
  write_pcd(dir / "c.pcd", cloud, true);
  const double max_range = 3.2;
  std::vector<Eigen::Vector3f> kept;
  for (const auto& p : cloud) {
    const double r = p.cast<double>().norm();
    ASSERT_GT(std::abs(r - max_range), 1e-6) << "the test cloud straddles the range limit";
    if (r <= max_range) kept.push_back(p);
  }
  ASSERT_GT(kept.size(), 500u);
  ASSERT_LT(kept.size(), 2500u);
  const CliRun run =
      run_gmm({"fit", (dir / "c.pcd").string(), "--components", "6", "--max-range", str(max_range),
               "--output", (dir / "M.json").string(), "--report", (dir / "R.json").string()});
  ASSERT_EQ(run.exit_code, 0) << run.transcript();
  check_fit(dir / "M.json", dir / "R.json", kept);
}

TEST(SpeleoGmmCloudInput, FitWithHundredComponentsOnASmallCloudCosts40KPlus28PaperAndAtMost2100CompactBytes) {
  test::ScratchDir dir;
  const auto cloud = room_corner(5000, 11, 0);
  io::write_ply(dir / "corner.ply", cloud);
  const CliRun run = run_gmm({"fit", (dir / "corner.ply").string(), "--components", "100", "--output",
                              (dir / "M.json").string(), "--report", (dir / "R.json").string()});
  ASSERT_EQ(run.exit_code, 0) << run.transcript();
  const MapFile map = check_fit(dir / "M.json", dir / "R.json", cloud);
  const nlohmann::json report = load_json(dir / "R.json");
  expect_hundred_components_requested(map, report);
  const CliRun enc = run_gmm({"encode", (dir / "M.json").string(), "--output", (dir / "M.sgmm").string()});
  ASSERT_EQ(enc.exit_code, 0) << enc.transcript();
  EXPECT_EQ(std::filesystem::file_size(dir / "M.sgmm"), report["bytes_compact"].get<std::size_t>());
}

// ---------------------------------------------------------------------------------------------------------
// 16-bit depth PNGs, written by the test with io::write_depth_png from a synthetic depth image.

struct Camera {
  double fx = 80.0, fy = 82.0, cx = 47.5, cy = 35.5;
  [[nodiscard]] std::string arg() const { return str(fx) + "," + str(fy) + "," + str(cx) + "," + str(cy); }
};

constexpr int kW = 96, kH = 72;

/// A tilted, rippled wall 1..3.7 m away with holes (depth 0) on a diagonal pattern.
sensors::DepthImage synthetic_depth() {
  sensors::DepthImage img{kW, kH, std::vector<float>(static_cast<std::size_t>(kW) * kH, 0.0f)};
  for (int v = 0; v < kH; ++v) {
    for (int u = 0; u < kW; ++u) {
      if ((u + 2 * v) % 7 == 0) continue;  // no return
      img.at(u, v) =
          static_cast<float>(1.0 + 0.02 * u + 0.01 * v + 0.05 * std::sin(0.3 * u) * std::cos(0.2 * v));
    }
  }
  return img;
}

/// The points the PNG holds, computed here: value = round(depth * scale), 0 = no return, z = value / scale,
/// x = (u - cx) z / fx, y = (v - cy) z / fy; kept when z <= max_range.
std::vector<Eigen::Vector3f> expected_points(const sensors::DepthImage& img, double scale, const Camera& cam,
                                             double max_range) {
  std::vector<Eigen::Vector3f> pts;
  for (int v = 0; v < kH; ++v) {
    for (int u = 0; u < kW; ++u) {
      const long value = std::lround(static_cast<double>(img.at(u, v)) * scale);
      if (value == 0) continue;
      const double z = static_cast<float>(static_cast<double>(value) / scale);
      if (z > max_range) continue;
      pts.emplace_back(static_cast<float>((u - cam.cx) * z / cam.fx),
                       static_cast<float>((v - cam.cy) * z / cam.fy), static_cast<float>(z));
    }
  }
  return pts;
}

TEST(SpeleoGmmDepthPng, FitAtTumAndKinectDepthScalesBackProjectsEveryNonzeroPixel) {
  test::ScratchDir dir;
  const sensors::DepthImage img = synthetic_depth();
  const Camera cam;
  for (const double scale : {5000.0, 1000.0}) {
    SCOPED_TRACE("depth scale " + str(scale));
    const auto png = dir / ("depth" + std::to_string(static_cast<int>(scale)) + ".png");
    io::write_depth_png(png, img, scale);
    const auto pts = expected_points(img, scale, cam, std::numeric_limits<double>::infinity());
    const std::size_t holes = static_cast<std::size_t>(kW) * kH - pts.size();
    ASSERT_GT(holes, 900u);  // the pattern's holes are there
    const std::vector<std::string> input{png.string(), "--camera", cam.arg(), "--depth-scale", str(scale)};
    std::vector<std::string> args{"fit"};
    args.insert(args.end(), input.begin(), input.end());
    for (const std::string& a :
         std::vector<std::string>{"--components", "10", "--output", (dir / "M.json").string(), "--report",
                                  (dir / "R.json").string()}) {
      args.push_back(a);
    }
    const CliRun run = run_gmm(args);
    ASSERT_EQ(run.exit_code, 0) << run.transcript();
    // Float rounding of the back-projection may differ in the last bit from the oracle's.
    check_fit(dir / "M.json", dir / "R.json", pts, 1e-5);
    expect_score_prints(dir / "M.json", input,
                        load_json(dir / "R.json")["mean_log_likelihood"].get<double>());
  }
}

TEST(SpeleoGmmDepthPng, MaxRangeKeepsOnlyPixelsAtOrNearerThanThatDepth) {
  test::ScratchDir dir;
  const sensors::DepthImage img = synthetic_depth();
  const Camera cam;
  // Midway between quantisation levels at both scales, so no pixel sits on the limit.
  const double max_range = 2.5005;
  for (const double scale : {5000.0, 1000.0}) {
    SCOPED_TRACE("depth scale " + str(scale));
    const auto png = dir / "depth.png";
    io::write_depth_png(png, img, scale);
    const auto pts = expected_points(img, scale, cam, max_range);
    const auto all = expected_points(img, scale, cam, std::numeric_limits<double>::infinity());
    ASSERT_LT(pts.size(), all.size() * 3 / 4);
    ASSERT_GT(pts.size(), all.size() / 4);
    const CliRun run = run_gmm({"fit", png.string(), "--camera", cam.arg(), "--depth-scale", str(scale),
                                "--max-range", str(max_range), "--components", "8", "--output",
                                (dir / "M.json").string(), "--report", (dir / "R.json").string()});
    ASSERT_EQ(run.exit_code, 0) << run.transcript();
    check_fit(dir / "M.json", dir / "R.json", pts, 1e-5);
  }
}

TEST(SpeleoGmmDepthPng, FitAcceptsAnUpperCasePngExtensionLikeTheReader) {
  test::ScratchDir dir;
  const sensors::DepthImage img = synthetic_depth();
  const Camera cam;
  const auto png = dir / "DEPTH.PNG";
  io::write_depth_png(png, img, 5000.0);
  const CliRun run =
      run_gmm({"fit", png.string(), "--camera", cam.arg(), "--depth-scale", "5000", "--components", "6",
               "--output", (dir / "M.json").string(), "--report", (dir / "R.json").string()});
  ASSERT_EQ(run.exit_code, 0) << run.transcript();
  check_fit(dir / "M.json", dir / "R.json",
            expected_points(img, 5000.0, cam, std::numeric_limits<double>::infinity()), 1e-5);
}

TEST(SpeleoGmmDepthPng, FitWithoutCameraFailsNamingTheFileAndTheCameraOption) {
  test::ScratchDir dir;
  const auto png = dir / "depth.png";
  io::write_depth_png(png, synthetic_depth(), 5000.0);
  const CliRun run = run_gmm({"fit", png.string(), "--depth-scale", "5000", "--output",
                              (dir / "M.json").string(), "--report", (dir / "R.json").string()});
  EXPECT_NE(run.exit_code, 0) << run.transcript();
  EXPECT_NE(run.err.find(png.string()), std::string::npos) << run.transcript();
  EXPECT_NE(run.err.find("--camera"), std::string::npos) << run.transcript();
  EXPECT_FALSE(std::filesystem::exists(dir / "M.json"));
  EXPECT_FALSE(std::filesystem::exists(dir / "R.json"));
}

// ---------------------------------------------------------------------------------------------------------

TEST(SpeleoGmmDemo, DemoWritesAMapAndAReportWithTheSameFieldsAsFit) {
  test::ScratchDir dir;
  const auto map_path = dir / "M.json";
  const auto report_path = dir / "R.json";
  const CliRun run = run_gmm({"demo", "--output", map_path.string(), "--report", report_path.string()});
  ASSERT_EQ(run.exit_code, 0) << run.transcript();
  EXPECT_FALSE(run.out.empty()) << "the demo prints its summary";
  const MapFile map = load_map_checked(map_path);
  const nlohmann::json report = load_report_checked(report_path);
  const std::size_t k = map.components.size();
  EXPECT_GT(k, 0u);
  EXPECT_EQ(report.value("components", std::size_t{0}), k);
  EXPECT_EQ(report.value("points", std::size_t{0}), map.support);
  EXPECT_GT(map.support, 1000u);
  EXPECT_EQ(report.value("bytes_paper", std::size_t{0}), paper_bytes(k));
  EXPECT_EQ(report.value("bytes_compact", std::size_t{0}), compact_bytes(k));
  const CliRun enc = run_gmm({"encode", map_path.string(), "--output", (dir / "M.sgmm").string()});
  ASSERT_EQ(enc.exit_code, 0) << enc.transcript();
  EXPECT_EQ(std::filesystem::file_size(dir / "M.sgmm"), report["bytes_compact"].get<std::size_t>());
}

}  // namespace
}  // namespace speleo::cli_test
