// speleo-gmm on bad input: a non-zero exit, stderr naming the file and the problem, and no output file left
// behind (a file that was already there stays byte-identical).
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <functional>
#include <limits>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli_oracles.hpp"
#include "speleo/io/ply_writer.hpp"
#include "speleo/io/png_depth.hpp"
#include "test_env.hpp"

namespace speleo::cli_test {
namespace {

namespace fs = std::filesystem;

const char* const kGoodMap = R"({"support": 10, "pose": [0, 0, 0, 0, 0, 0], "components": [
  {"weight": 0.5, "mean": [0, 0, 1], "cov": [0.01, 0, 0, 0.01, 0, 0.01]},
  {"weight": 0.5, "mean": [1, 0, 2], "cov": [0.02, 0, 0, 0.02, 0, 0.02]}]})";

std::vector<Eigen::Vector3f> small_cloud(std::size_t n) {
  std::vector<Eigen::Vector3f> pts;
  for (std::size_t i = 0; i < n; ++i) {
    const float t = static_cast<float>(i);
    pts.emplace_back(0.1f * t, 0.05f * t * t, 1.0f + 0.01f * t);
  }
  return pts;
}

/// A binary PCD whose header promises 1000 points but whose data holds 400.
void write_truncated_pcd(const fs::path& path) {
  write_pcd(path, small_cloud(1000), true);
  std::string bytes = test::read_file(path);
  bytes.resize(bytes.size() - 600 * 12);
  test::write_file(path, bytes);
}

sensors::DepthImage flat_depth(int w, int h) {
  return sensors::DepthImage{w, h, std::vector<float>(static_cast<std::size_t>(w) * h, 1.5f)};
}

std::function<void(const fs::path&)> truncated_pcd() {
  return [](const fs::path& d) { write_truncated_pcd(d / "cut.pcd"); };
}

/// Writes bad.sgmm: a valid encoding (made by speleo-gmm encode) cut short, or with its magic changed.
std::function<void(const fs::path&)> spoiled_encoding(bool cut);

struct BadCase {
  std::string name;                           ///< the test's name: what is wrong
  std::function<void(const fs::path&)> make;  ///< writes the bad (and good) inputs into the folder
  std::vector<std::string> args;              ///< "@x" stands for the folder's file x
  std::string named;                          ///< "@x": the file stderr must name
  std::vector<std::string> problem;           ///< stderr must contain one of these (any case)
  std::vector<std::string> outputs;           ///< "@x": files the command would write
};

std::string resolve(const std::string& arg, const fs::path& dir) {
  return !arg.empty() && arg[0] == '@' ? (dir / arg.substr(1)).string() : arg;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

const std::vector<std::string> kFitOutputs{"--output", "@MAP.json", "--report", "@REPORT.json"};

std::vector<std::string> fit(std::vector<std::string> args) {
  args.insert(args.begin(), "fit");
  args.insert(args.end(), kFitOutputs.begin(), kFitOutputs.end());
  return args;
}

std::vector<BadCase> bad_cases() {
  const std::vector<std::string> fit_out{"@MAP.json", "@REPORT.json"};
  auto good_map = [](const fs::path& d) { test::write_file(d / "good.json", kGoodMap); };
  auto good_cloud = [](const fs::path& d) { io::write_ply(d / "good.ply", small_cloud(50)); };
  std::string bad_weights = kGoodMap;
  bad_weights.replace(bad_weights.find("0.5"), 3, "0.9");
  std::string not_positive_definite = kGoodMap;
  not_positive_definite.replace(not_positive_definite.find("0.01, 0, 0, 0.01"), 16, "0.01, 0.5, 0, 0.01");
  return {
      {"FitOfATruncatedPcd",
       truncated_pcd(),
       fit({"@cut.pcd"}),
       "@cut.pcd",
       {"truncat", "ends early", "too short", "short", "expected"},
       fit_out},
      {"FitOfAnEightBitPngGivenAsDepth",
       [](const fs::path& d) {
         write_png_gray8(d / "grey.png", 32, 24, std::vector<std::uint8_t>(32 * 24, 100));
       },
       fit({"@grey.png", "--camera", "30,30,15.5,11.5"}),
       "@grey.png",
       {"bit depth", "16"},
       fit_out},
      {"FitOfACloudOfNaNs",
       [](const fs::path& d) {
         const float nan = std::numeric_limits<float>::quiet_NaN();
         io::write_ply(d / "nan.ply", std::vector<Eigen::Vector3f>(100, Eigen::Vector3f(nan, nan, nan)));
       },
       fit({"@nan.ply"}),
       "@nan.ply",
       {"no valid point"},
       fit_out},
      {"FitOfAPcdOfNaNs",
       [](const fs::path& d) {
         const float nan = std::numeric_limits<float>::quiet_NaN();
         write_pcd(d / "nan.pcd", std::vector<Eigen::Vector3f>(100, Eigen::Vector3f(nan, nan, nan)), false);
       },
       fit({"@nan.pcd"}),
       "@nan.pcd",
       {"no valid point"},
       fit_out},
      {"FitWithMoreComponentsThanPoints",
       [](const fs::path& d) { io::write_ply(d / "five.ply", small_cloud(5)); },
       fit({"@five.ply", "--components", "6"}),
       "@five.ply",
       {"--components"},
       fit_out},
      {"FitOfAMissingFile",
       [](const fs::path&) {},
       fit({"@absent.pcd"}),
       "@absent.pcd",
       {"not found"},
       fit_out},
      {"FitOfAMissingPng",
       [](const fs::path&) {},
       fit({"@absent.png", "--camera", "30,30,15.5,11.5"}),
       "@absent.png",
       {"not found"},
       fit_out},
      {"FitOfAFileWithAnUnknownExtension",
       [](const fs::path& d) { test::write_file(d / "cloud.xyz", "1 2 3\n"); },
       fit({"@cloud.xyz"}),
       "@cloud.xyz",
       {"extension"},
       fit_out},
      {"FitWithACameraOfThreeNumbers",
       [](const fs::path& d) { io::write_depth_png(d / "depth.png", flat_depth(32, 24), 1000.0); },
       fit({"@depth.png", "--camera", "30,30,15.5"}),
       "@depth.png",
       {"4 numbers", "fx,fy,cx,cy"},
       fit_out},
      {"FitWithACameraThatIsNotNumbers",
       [](const fs::path& d) { io::write_depth_png(d / "depth.png", flat_depth(32, 24), 1000.0); },
       fit({"@depth.png", "--camera", "30,thirty,15.5,11.5"}),
       "@depth.png",
       {"not a number"},
       fit_out},
      {"FitWhoseReportFolderDoesNotExist",
       good_cloud,
       {"fit", "@good.ply", "--components", "2", "--output", "@MAP.json", "--report", "@absent/REPORT.json"},
       "@absent/REPORT.json",
       {"failed", "no such"},
       {"@MAP.json"}},
      {"ScoreWithAMapThatIsNotJson",
       [&](const fs::path& d) {
         good_cloud(d);
         test::write_file(d / "cut.json", std::string(kGoodMap).substr(0, 60));
       },
       {"score", "@cut.json", "@good.ply"},
       "@cut.json",
       {"json", "parse", "syntax"},
       {}},
      {"ScoreOfAMissingInput",
       good_map,
       {"score", "@good.json", "@absent.ply"},
       "@absent.ply",
       {"not found"},
       {}},
      {"SampleWithAMapWhoseWeightsDoNotSumToOne",
       [=](const fs::path& d) { test::write_file(d / "weights.json", bad_weights); },
       {"sample", "@weights.json", "--count", "10", "--output", "@OUT.ply"},
       "@weights.json",
       {"weight"},
       {"@OUT.ply"}},
      {"SampleOfAMissingMap",
       [](const fs::path&) {},
       {"sample", "@absent.json", "--count", "10", "--output", "@OUT.ply"},
       "@absent.json",
       {"not found"},
       {"@OUT.ply"}},
      {"EncodeOfAMapWithACovarianceThatIsNotPositiveDefinite",
       [=](const fs::path& d) { test::write_file(d / "cov.json", not_positive_definite); },
       {"encode", "@cov.json", "--output", "@MAP.sgmm"},
       "@cov.json",
       {"positive definite"},
       {"@MAP.sgmm"}},
      {"EncodeOfAMapMissingAField",
       [](const fs::path& d) {
         test::write_file(d / "nopose.json", R"({"support": 3, "components": [
           {"weight": 1, "mean": [0, 0, 1], "cov": [1, 0, 0, 1, 0, 1]}]})");
       },
       {"encode", "@nopose.json", "--output", "@MAP.sgmm"},
       "@nopose.json",
       {"pose"},
       {"@MAP.sgmm"}},
      {"DecodeOfATruncatedSgmm",
       spoiled_encoding(true),
       {"decode", "@bad.sgmm", "--output", "@OUT.json"},
       "@bad.sgmm",
       {"short", "length", "size", "truncat", "bytes"},
       {"@OUT.json"}},
      {"DecodeOfAnSgmmWithAWrongMagic",
       spoiled_encoding(false),
       {"decode", "@bad.sgmm", "--output", "@OUT.json"},
       "@bad.sgmm",
       {"magic"},
       {"@OUT.json"}},
      {"DecodeOfAMissingSgmm",
       [](const fs::path&) {},
       {"decode", "@absent.sgmm", "--output", "@OUT.json"},
       "@absent.sgmm",
       {"not found"},
       {"@OUT.json"}},
  };
}

void PrintTo(const BadCase& c, std::ostream* os) {
  *os << c.name;
}

std::function<void(const fs::path&)> spoiled_encoding(bool cut) {
  return [cut](const fs::path& d) {
    test::write_file(d / "good.json", kGoodMap);
    const CliRun enc =
        run_gmm({"encode", (d / "good.json").string(), "--output", (d / "good.sgmm").string()});
    ASSERT_EQ(enc.exit_code, 0) << enc.transcript();
    std::string bytes = test::read_file(d / "good.sgmm");
    ASSERT_EQ(bytes.size(), 68u + 2u * 17u);
    if (cut) {
      bytes.resize(bytes.size() - 5);
    } else {
      bytes[0] = 'X';
    }
    test::write_file(d / "bad.sgmm", bytes);
  };
}

class SpeleoGmmRefusesBadInput : public testing::TestWithParam<BadCase> {};

void expect_refused(const BadCase& c, const fs::path& dir, const char* when) {
  SCOPED_TRACE(when);
  std::vector<std::string> args;
  for (const auto& a : c.args) args.push_back(resolve(a, dir));
  const CliRun run = run_gmm(args);
  EXPECT_NE(run.exit_code, 0) << run.transcript();
  EXPECT_LT(run.exit_code, 128) << "killed by a signal:\n" << run.transcript();
  EXPECT_NE(run.err.find(resolve(c.named, dir)), std::string::npos)
      << "stderr does not name " << resolve(c.named, dir) << ":\n"
      << run.transcript();
  const std::string err = lower(run.err);
  EXPECT_TRUE(std::any_of(c.problem.begin(), c.problem.end(),
                          [&](const std::string& p) { return err.find(lower(p)) != std::string::npos; }))
      << "stderr does not say what is wrong (expected one of: " << testing::PrintToString(c.problem) << "):\n"
      << run.transcript();
  EXPECT_TRUE(run.out.empty() || run.out.find("speleo-gmm:") == std::string::npos) << run.transcript();
}

TEST_P(SpeleoGmmRefusesBadInput, NamingTheFileAndTheProblemAndLeavingNoOutputBehind) {
  const BadCase& c = GetParam();
  test::ScratchDir dir;
  c.make(dir.path());
  expect_refused(c, dir.path(), "no outputs existed before");
  for (const auto& out : c.outputs) {
    EXPECT_FALSE(fs::exists(resolve(out, dir.path()))) << resolve(out, dir.path()) << " was left behind";
  }
  // Nor any temporary file.
  std::vector<std::string> names;
  for (const auto& entry : fs::recursive_directory_iterator(dir.path())) {
    names.push_back(entry.path().filename().string());
  }
  for (const auto& name : names) EXPECT_EQ(name.find(".tmp"), std::string::npos) << name << " left behind";
}

TEST_P(SpeleoGmmRefusesBadInput, NamingTheFileAndTheProblemAndLeavingExistingOutputsByteIdentical) {
  const BadCase& c = GetParam();
  test::ScratchDir dir;
  c.make(dir.path());
  std::vector<std::pair<fs::path, std::string>> before;
  for (const auto& out : c.outputs) {
    const fs::path p = resolve(out, dir.path());
    const std::string bytes = "precious " + p.filename().string() + " \x01\x02\xff\n";
    test::write_file(p, bytes);
    before.emplace_back(p, bytes);
  }
  expect_refused(c, dir.path(), "the outputs existed before");
  for (const auto& [p, bytes] : before) {
    ASSERT_TRUE(fs::exists(p)) << p << " was removed";
    EXPECT_EQ(test::read_file(p), bytes) << p << " was changed";
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, SpeleoGmmRefusesBadInput, testing::ValuesIn(bad_cases()),
                         [](const testing::TestParamInfo<BadCase>& info) { return info.param.name; });

}  // namespace
}  // namespace speleo::cli_test
