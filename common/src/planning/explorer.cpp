#include "speleo/planning/explorer.hpp"

#include "speleo/planning/collision_checker.hpp"

#include <cmath>
#include <stdexcept>

namespace speleo::planning {

void ExplorerOptions::validate() const {
  planner.validate();
  inter_robot.validate();
  if (replan_phase && !(*replan_phase >= 0.0 && *replan_phase < planner.replan_period))
    throw std::invalid_argument("planning: replan_phase must be in [0, replan_period)");
}

namespace {

/// The first planning slot at or after @p start: @p start itself, or phase + k period.
[[nodiscard]] double first_slot(double start, const std::optional<double>& phase, double period) {
  if (!phase) return start;
  const double slot = *phase + std::ceil((start - *phase) / period - 1e-9) * period;
  return slot < start - 1e-9 ? slot + period : slot;
}

}  // namespace

double staggered_phase(const RobotRank& own, const std::vector<RobotRank>& team, double period) {
  if (!(period > 0.0) || !std::isfinite(period)) throw std::invalid_argument("planning: period must be > 0");
  std::size_t before = 0, found = 0;
  for (const RobotRank& r : team) {
    before += r < own ? 1 : 0;
    found += !(r < own) && !(own < r) ? 1 : 0;
  }
  if (found != 1) throw std::invalid_argument("planning: the robot's rank must be in the team once");
  return static_cast<double>(before) * period / static_cast<double>(team.size());
}

Explorer::Explorer(const FlatState& start, const ExplorerOptions& options)
    : options_((options.validate(), options)), planner_(options.planner) {
  if (!start.finite()) throw std::invalid_argument("planning: explorer start state must be finite");
  state_ = start;
  time_ = start.time;
  next_replan_ = first_slot(start.time, options_.replan_phase, options_.planner.replan_period);
  primitive_ = planner_.library().stopping(start);
  stopping_ = planner_.library().stopping(primitive_.end());
}

bool Explorer::vertical_known(const occupancy::OccupancyGrid& grid, const MotionPrimitive& primitive) const {
  const double reach = options_.planner.collision.radius + grid.resolution();
  const int steps = static_cast<int>(std::ceil(reach / grid.resolution()));
  for (const FlatState& s : primitive.samples()) {
    const double vz = s.velocity.z();
    if (std::abs(vz) <= 0.01) continue;
    const double dir = vz > 0.0 ? 1.0 : -1.0;
    for (int k = 1; k <= steps; ++k) {
      const Eigen::Vector3d q =
          s.position + Eigen::Vector3d(0, 0, dir * std::min(reach, k * grid.resolution()));
      const auto index = grid.index_of(q);
      if (!index || grid.occupancy(*index) == occupancy::Occupancy::unknown) return false;
    }
  }
  return true;
}

bool Explorer::committed_free(const occupancy::OccupancyGrid& grid) const {
  const CollisionChecker checker(grid, options_.planner.collision);
  return checker.primitive_free(primitive_) && checker.primitive_free(stopping_);
}

FlatState Explorer::committed_state(double t) const {
  double dt = t - primitive_.start().time;
  if (dt <= primitive_.duration()) return primitive_.state_at(std::max(0.0, dt));
  dt -= primitive_.duration();
  if (dt <= stopping_.duration()) return stopping_.state_at(dt);
  FlatState hover = stopping_.end();
  hover.velocity.setZero();
  hover.yaw_rate = 0.0;
  hover.time = t;
  return hover;
}

const ExplorerCycle& Explorer::replan(const occupancy::OccupancyGrid& grid,
                                      const std::vector<PeerTrajectory>& peers, std::uint64_t seed) {
  FlatState current = state_;
  current.time = time_;
  InterRobotChecker checker(options_.inter_robot, options_.rank, current.position, peers);
  FirstDepthFilter filter;
  const bool inter = checker.active_peers() > 0;
  if (inter || options_.known_vertical_motion) {
    filter = [&](const MotionPrimitive& p, const MotionPrimitive& s) {
      if (options_.known_vertical_motion && !(vertical_known(grid, p) && vertical_known(grid, s))) {
        ++stats_.vertical_rejected;
        return false;
      }
      return !inter || checker.candidate_free(p, s);
    };
  }
  cycle_ = ExplorerCycle{};
  cycle_.time = time_;
  cycle_.plan = planner_.plan(grid, current, options_.planner.budget, seed, filter);
  cycle_.inter_robot = checker.stats();
  ++stats_.cycles;
  stats_.inter_robot_rejected += cycle_.inter_robot.conflicts;
  if (cycle_.plan.safe && !cycle_.plan.primitives.empty()) {
    primitive_ = cycle_.plan.primitives.front();
    stopping_ = cycle_.plan.stopping;
    cycle_.adopted = true;
    ++stats_.adopted;
  } else {
    ++stats_.fallbacks;
    const MotionPrimitive& stop = cycle_.plan.stopping;
    const bool stop_safe =
        options_.stop_without_plan && cycle_.plan.stopping_safe && !stop.samples().empty() &&
        (!options_.known_vertical_motion || vertical_known(grid, stop)) &&
        (!inter || checker.trajectory_free(timed_positions(stop, planner_.library().stopping(stop.end()))));
    // Moving (at rest there is nothing left to brake) along a motion the grid now blocks: brake anyway.
    const bool emergency = !stop_safe && options_.stop_without_plan && options_.emergency_stop &&
                           !stop.samples().empty() && state_.velocity.norm() > 1e-6 && !committed_free(grid);
    if (stop_safe || emergency) {
      primitive_ = stop;
      stopping_ = planner_.library().stopping(stop.end());
      ++stats_.stopped;
      stats_.emergency_stops += emergency ? 1 : 0;
    }
  }
  // Next cycle one period after this one (not after now + period: a late call does not drift the rate).
  while (next_replan_ <= time_ + 1e-9) next_replan_ += options_.planner.replan_period;
  return cycle_;
}

const FlatState& Explorer::advance(double dt) {
  if (!(dt >= 0.0) || !std::isfinite(dt)) throw std::invalid_argument("planning: explorer dt must be >= 0");
  time_ += dt;
  const FlatState next = committed_state(time_);
  stats_.distance_m += (next.position - state_.position).norm();
  state_ = next;
  state_.time = time_;
  return state_;
}

std::vector<TimedPosition> Explorer::shared_trajectory() const {
  std::vector<TimedPosition> out;
  out.push_back({time_, state_.position});
  for (const FlatState& s : primitive_.samples()) {
    if (s.time > time_ + 1e-9) out.push_back({s.time, s.position});
  }
  for (std::size_t i = 1; i < stopping_.samples().size(); ++i) {
    const FlatState& s = stopping_.samples()[i];
    if (s.time > time_ + 1e-9) out.push_back({s.time, s.position});
  }
  return out;
}

}  // namespace speleo::planning
