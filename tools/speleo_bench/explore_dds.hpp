#pragma once
/// @file explore_dds.hpp
/// @brief `speleo-bench explore --mode dds | tc` (issue 8, item 5): every trial a real exploring mission on
/// this machine (deploy/mission's run_mission: one speleo-robot process per robot and a speleo-mothership,
/// over Fast DDS on UDP loopback), scored against the same ground truth as `--mode fast`.
///
/// A trial (method m, rate r, trial k): DIR/runs/<m>_<r>_trial<k>/mission.yaml is written and run
/// (output in .../run/): world --world; robot i (id i + 1, planner priority i, planner seed (seed + k) x 100
/// + i) starts where the fast mode starts robot i (centreline node 1 + (N - 1 - i) x 2, facing the next);
/// `method: m` (og: `baseline: {resolution: 0.2}`, the fast mode's grid resolution); each robot's link
/// budget the rate as a Fast DDS flow controller (rate x 100 ms per 100 ms; none for unlimited); 320 x 240
/// noisy frames at --frame-rate, K = 100, 30 EM iterations, lambda 0.6, planner budget --budget; explore
/// --duration team seconds; the mission is stopped when every robot has settled or after duration /
/// time_scale + --margin wall seconds, whichever comes first. The mission's `coverage_log:` is the ground
/// truth's lattice: each robot records the voxels its own rays observe (every 4th valid point of every frame,
/// as the fast mode), per frame, and its map bytes sent and received at 1 Hz
/// (robot_agent/coverage_recorder.hpp).
///
/// Scoring. Team time 0 is the earliest robot's first frame. A voxel counts from the team time its frame's
/// rays were recorded (done_team_s: later than the frame's due time when the robot runs behind, so a robot
/// that falls behind on this machine is scored as late as it was), but never before the time the frame
/// shows (due_team_s: a robot paces its frames from its own start, some milliseconds off); coverage at each
/// second is the fraction of the ground truth's free and occupied voxels that some robot has observed by then
/// (the fast mode's definition, team_coverage.hpp). Bytes per robot at each second from its link log;
/// position from its flown.csv. Lateness (recorded, not hidden): per robot, frames processed of those due,
/// frame lateness (done - due: p50, p99, max), the planner's plan_lateness_s and plans_late from stats.json.
///
/// `--mode tc`: the same trial with every process in its own network namespace (deploy/netns/speleo-netns.sh
/// up PREFIX SUBNET robot<ID>:<10 + ID>:<rate>kbit ... mothership:20 before the trial, down after it; root or
/// CAP_NET_ADMIN needed, else exit 77 before any trial): each robot's veth shaped by tc tbf at the rate in
/// both directions (none for unlimited), discovery through a Fast DDS discovery server in the bridge's
/// namespace, and each robot's map traffic under a flow controller at kTcMapShare (0.6) of the rate divided
/// by its map readers (the peers and the mothership: a datagram is charged once however many it goes to),
/// datagrams capped at the veths' 1500-byte MTU (without the controller, Fast DDS's unpaced bursts into the
/// tbf lost keyframes and the peers' odometry leases; with 64 kB datagrams or the undivided share, OG never
/// got through: docs/evaluation.md).
///
/// Writes what --mode fast writes (time_to_coverage.json, summary.json, trials/*.csv, plots/*.png) plus
/// runs/ (each mission's own outputs). Exit 1 when a mission failed: its trial is still scored and marked
/// (mission_ok false) when its robots left their logs, else left out of the statistics (scored false, with
/// the problem).

#include "explore_bench.hpp"

namespace speleo::bench {

/// Runs the dds sweep; returns the process exit code (2: bad option; 1: a mission failed).
[[nodiscard]] int run_explore_dds(const ExploreBenchOptions& options);

}  // namespace speleo::bench
