// speleo-bench: measurements as ratios against a baseline run in the same process.
#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>

#include "evaluate_bench.hpp"
#include "explore_bench.hpp"
#include "explore_merge.hpp"
#include "gmm_bench.hpp"
#include "mission_evaluate.hpp"

int main(int argc, char** argv) {
  CLI::App app{"speleo-bench: Speleo's benchmarks (each beside its baseline, in one process)"};
  app.require_subcommand(1);
  speleo::bench::GmmBenchOptions gmm;
  auto* gmm_cmd =
      app.add_subcommand("gmm", "fast EM vs the reference EM on a 640x480 frame and its 320x240 decimation");
  gmm_cmd->add_option("--input", gmm.input, "organised .pcd/.ply frame (default: the synthetic tunnel)");
  gmm_cmd->add_option("--components", gmm.components, "K")->check(CLI::Range(1, 65535));
  gmm_cmd->add_option("--repeats", gmm.repeats, "fast fits per seed")->check(CLI::Range(1, 10000));
  gmm_cmd->add_option("--seeds", gmm.seeds, "seeds 1..N for the fast fitter")->check(CLI::Range(1, 100));
  gmm_cmd->add_option("--budget-iterations", gmm.budget_iterations, "iteration cap of the time-boxed run")
      ->check(CLI::Range(1, 1000));
  gmm_cmd->add_option("--reference-iterations", gmm.reference_iterations, "reference EM iteration cap");
  gmm_cmd
      ->add_option("--split-merge-moves", gmm.split_merge_moves,
                   "fast fitter: split-and-merge moves per check (0 = off)")
      ->check(CLI::Range(0, 64));
  gmm_cmd->add_flag("--skip-full-reference", gmm.skip_full_reference, "no reference run at full resolution");
  gmm_cmd->add_option("--output", gmm.output, "write the JSON results here");
  speleo::bench::EvaluateOptions evaluate;
  auto* evaluate_cmd = app.add_subcommand(
      "evaluate",
      "the paper's memory table (--scan) or communication table (--mission): GMM vs OG and OctoMap");
  speleo::bench::MissionEvaluateOptions mission;
  auto* scan_opt =
      evaluate_cmd->add_option("--scan", evaluate.scan, "one .pcd/.ply cloud in the sensor frame");
  auto* mission_opt = evaluate_cmd->add_option(
      "--mission", mission.mission, "a mission YAML: the communication table of its simulated flight");
  scan_opt->excludes(mission_opt);
  mission_opt->excludes(scan_opt);
  evaluate_cmd->add_option("--resolutions", mission.resolutions, "--mission: voxel edges, m")
      ->expected(1, -1)
      ->needs(mission_opt);
  evaluate_cmd->add_option("--link-bps", mission.link_bits_per_second, "--mission: link bit rate")
      ->needs(mission_opt);
  evaluate_cmd
      ->add_option(
          "--run", mission.run,
          "--mission: a speleo-mission run folder of this mission, compared end to end (end_to_end.json)")
      ->needs(mission_opt)
      ->check(CLI::ExistingDirectory);
  evaluate_cmd
      ->add_option("--om-insert-min-resolution", mission.om_insert_min_resolution,
                   "--mission: OM's trees by insertPointCloud at resolutions >= this (finer: rebuilt from "
                   "the change sets)")
      ->needs(mission_opt)
      ->check(CLI::PositiveNumber);
  evaluate_cmd
      ->add_option("--products", mission.products,
                   "--mission: write the relay's offered load per method and resolution into this folder")
      ->needs(mission_opt);
  evaluate_cmd->add_option("--components", evaluate.components, "K of the memory table")
      ->check(CLI::Range(1, 4096));
  evaluate_cmd->add_option("--seed", evaluate.seed, "EM seeding and GMM sampling");
  evaluate_cmd->add_option("--sweep", evaluate.sweep, "K values of the fidelity-vs-bytes curves")
      ->check(CLI::Range(1, 4096))
      ->expected(0, -1);
  evaluate_cmd->add_option("--output", evaluate.output, "results folder")->required();
  evaluate_cmd->add_flag("--quiet", evaluate.quiet, "no progress bar");
  speleo::bench::ExploreBenchOptions explore;
  auto* explore_cmd = app.add_subcommand(
      "explore", "exploring teams, GMM vs OG map sharing under link budgets: coverage and time to 25-85 %");
  explore_cmd->add_option("--robots", explore.robots, "robots per team")->check(CLI::Range(1, 16));
  explore_cmd->add_option("--method", explore.methods, "gmm, og (comma list)")
      ->delimiter(',')
      ->expected(1, -1);
  explore_cmd->add_option("--rate", explore.rates, "per-robot link, Mbit/s or unlimited (comma list)")
      ->delimiter(',')
      ->expected(1, -1);
  explore_cmd->add_option("--trials", explore.trials, "trials per method and rate")
      ->check(CLI::Range(1, 10000));
  explore_cmd->add_option("--duration", explore.duration_s, "seconds per trial")->check(CLI::Range(1.0, 1e5));
  explore_cmd
      ->add_option("--mode", explore.mode,
                   "fast (discrete events, no DDS), dds (real robots, flow controllers) or tc (real robots, "
                   "netns + tc tbf)")
      ->check(CLI::IsMember({"fast", "dds", "tc"}));
  explore_cmd->add_option("--domain", explore.domain_id, "dds: DDS domain of the trials' missions")
      ->check(CLI::Range(0, 232));
  explore_cmd->add_option("--time-scale", explore.time_scale, "dds: team seconds per wall second")
      ->check(CLI::Range(0.01, 10.0));
  explore_cmd->add_option("--margin", explore.margin_s, "dds: wall seconds a trial may run past its duration")
      ->check(CLI::Range(0.0, 3600.0));
  explore_cmd->add_option("--robot-bin", explore.robot_executable, "dds: speleo-robot executable");
  explore_cmd->add_option("--mothership-bin", explore.mothership_executable,
                          "dds: speleo-mothership executable");
  explore_cmd->add_option("--netns-prefix", explore.netns_prefix,
                          "tc: network namespace prefix (1-8 a-z0-9)");
  explore_cmd->add_option("--netns-subnet", explore.netns_subnet, "tc: the namespaces' /24, three octets");
  explore_cmd->add_option("--netns-script", explore.netns_script, "tc: deploy/netns/speleo-netns.sh");
  explore_cmd->add_option("--seed", explore.seed, "trial k uses seed + k");
  explore_cmd->add_option("--world", explore.world, "world spec (procedural:..., .world, mesh)");
  explore_cmd->add_option("--budget", explore.budget, "MCTS iterations per planning cycle")
      ->check(CLI::Range(1, 100000));
  explore_cmd->add_option("--frame-rate", explore.frame_rate_hz, "depth frames per second per robot")
      ->check(CLI::Range(0.1, 10.0));
  explore_cmd->add_option("--truth-resolution", explore.truth_resolution_m, "coverage voxels, m")
      ->check(CLI::Range(0.05, 2.0));
  explore_cmd->add_option("--output", explore.output, "results folder")->required();
  explore_cmd->add_flag("--quiet", explore.quiet, "no progress bar");
  speleo::bench::ExploreMergeOptions merge;
  auto* merge_cmd = app.add_subcommand(
      "explore-merge",
      "parts of an explore sweep (other seeds, methods, rates) as one, with paired GMM - OG");
  merge_cmd->add_option("--output", merge.output, "results folder")->required();
  merge_cmd->add_option("inputs", merge.inputs, "folders written by speleo-bench explore")->required();
  CLI11_PARSE(app, argc, argv);
  try {
    if (gmm_cmd->parsed()) return speleo::bench::run_gmm_bench(gmm);
    if (explore_cmd->parsed()) return speleo::bench::run_explore_bench(explore);
    if (merge_cmd->parsed()) return speleo::bench::run_explore_merge(merge);
    if (evaluate_cmd->parsed() && mission_opt->count() > 0) {
      mission.output = evaluate.output;
      mission.seed = evaluate.seed;
      mission.quiet = evaluate.quiet;
      return speleo::bench::run_mission_evaluate(mission);
    }
    if (evaluate_cmd->parsed() && scan_opt->count() == 0) {
      std::cerr << "speleo-bench evaluate: give --scan FILE or --mission MISSION.yaml\n";
      return 2;
    }
    if (evaluate_cmd->parsed()) return speleo::bench::run_evaluate(evaluate);
  } catch (const std::exception& e) {
    std::cerr << "speleo-bench: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
