// speleo-gmm: fit, score, sample and encode Gaussian mixture maps of point clouds and depth images.
#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>

#include "gmm_commands.hpp"

namespace {

void add_input_options(CLI::App* cmd, speleo::tools::InputArgs& in) {
  cmd->add_option("INPUT", in.input, ".pcd, .ply or 16-bit depth .png")->required();
  cmd->add_option("--camera", in.camera, "fx,fy,cx,cy (pixels), needed for a depth PNG");
  cmd->add_option("--depth-scale", in.depth_scale, "PNG units per metre (TUM 5000, Kinect 1000)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--max-range", in.max_range, "drop points farther than this (metres)")
      ->check(CLI::PositiveNumber);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace speleo::tools;
  CLI::App app{"speleo-gmm: Gaussian mixture maps of depth data"};
  app.require_subcommand(1);

  FitArgs fit;
  auto* fit_cmd = app.add_subcommand("fit", "fit a GMM to a cloud or depth image");
  add_input_options(fit_cmd, fit.in);
  fit_cmd->add_option("--components", fit.components, "K")->check(CLI::Range(1, 4096));
  fit_cmd->add_option("--iterations", fit.max_iterations, "EM iteration cap")->check(CLI::Range(1, 100000));
  fit_cmd->add_option("--tolerance", fit.tolerance, "stop when the mean log-likelihood gains less")
      ->check(CLI::NonNegativeNumber);
  fit_cmd->add_option("--regularisation", fit.regularisation, "m^2 added to covariance diagonals")
      ->check(CLI::PositiveNumber);
  fit_cmd->add_option("--cells", fit.cells, "point cells the fast EM runs on");
  fit_cmd->add_option("--seed", fit.seed, "seeding");
  fit_cmd->add_flag("--reference", fit.reference, "use the straightforward reference EM (slow)");
  fit_cmd->add_option("--output", fit.output, "MAP.json");
  fit_cmd->add_option("--report", fit.report, "REPORT.json");

  std::filesystem::path score_map;
  InputArgs score_in;
  auto* score_cmd = app.add_subcommand("score", "mean log-likelihood of INPUT's valid points under MAP.json");
  score_cmd->add_option("MAP", score_map, "MAP.json")->required();
  add_input_options(score_cmd, score_in);

  SampleArgs sample;
  auto* sample_cmd = app.add_subcommand("sample", "draw points from a map");
  sample_cmd->add_option("MAP", sample.map, "MAP.json")->required();
  sample_cmd->add_option("--count", sample.count, "points to draw")->required();
  sample_cmd->add_option("--seed", sample.seed, "random seed");
  sample_cmd->add_option("--output", sample.output, "OUT.ply")->required();

  CodecArgs encode;
  auto* encode_cmd = app.add_subcommand("encode", "MAP.json -> compact MAP.sgmm");
  encode_cmd->add_option("MAP", encode.input, "MAP.json")->required();
  encode_cmd->add_option("--output", encode.output, "MAP.sgmm")->required();

  CodecArgs decode;
  auto* decode_cmd = app.add_subcommand("decode", "compact MAP.sgmm -> MAP.json");
  decode_cmd->add_option("SGMM", decode.input, "MAP.sgmm")->required();
  decode_cmd->add_option("--output", decode.output, "MAP.json")->required();

  std::filesystem::path demo_output, demo_report;
  auto* demo_cmd = app.add_subcommand("demo", "fit a GMM to a synthetic depth frame of a rough tunnel");
  demo_cmd->add_option("--output", demo_output, "MAP.json");
  demo_cmd->add_option("--report", demo_report, "REPORT.json");

  CLI11_PARSE(app, argc, argv);
  try {
    if (fit_cmd->parsed()) return run_fit(fit);
    if (score_cmd->parsed()) return run_score(score_map, score_in);
    if (sample_cmd->parsed()) return run_sample(sample);
    if (encode_cmd->parsed()) return run_encode(encode);
    if (decode_cmd->parsed()) return run_decode(decode);
    if (demo_cmd->parsed()) return run_demo(demo_output, demo_report);
  } catch (const std::exception& e) {
    std::cerr << "speleo-gmm: " << e.what() << "\n";
    return 1;
  }
  return 2;
}
