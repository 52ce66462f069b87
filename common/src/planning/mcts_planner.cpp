#include "speleo/planning/mcts_planner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

namespace speleo::planning {
namespace {

[[noreturn]] void bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument("planning: " + field + " " + why);
}

/// One tree node (index 0: the root, the current state).
struct Node {
  int parent = -1;
  std::size_t action = 0;
  int depth = 0;
  MotionPrimitive primitive;
  MotionPrimitive stopping;
  double path_return = 0.0;
  std::vector<std::uint32_t> newly;  // voxels this node's reward counted
  std::vector<int> children;
  std::vector<std::size_t> untried;  // actions not yet tried, in the order they will be
  double visits = 0.0;
  double total = 0.0;
  bool exhausted = false;  // every valid sequence below it is in the tree
};

/// What a search shares: the grid's checkers, the filter, the counted set, the best path so far.
class Search {
 public:
  Search(const PlannerOptions& options, const PrimitiveLibrary& library, const occupancy::OccupancyGrid& grid,
         const FlatState& current, CountedCells& counted, const FirstDepthFilter& filter)
      : options_(options),
        library_(library),
        grid_(grid),
        checker_(grid, options.collision),
        reward_(grid, options.sensor, options.information),
        counted_(counted),
        filter_(filter) {
    Node root;
    nodes_.push_back(std::move(root));
    current_ = current;
  }

  /// Marks @p n exhausted when it is (at the last depth, or no untried action and every child exhausted),
  /// and so on up the tree.
  void update_exhausted(int n, int max_depth) {
    for (; n >= 0; n = nodes_[n].parent) {
      Node& node = nodes_[n];
      bool done = node.depth >= max_depth || node.untried.empty();
      for (int c : node.children) done = done && nodes_[c].exhausted;
      if (!done) return;
      node.exhausted = true;
    }
  }

  [[nodiscard]] FlatState end_state(int n) const { return n == 0 ? current_ : nodes_[n].primitive.end(); }

  /// A valid primitive and stopping primitive for @p action from node @p parent's end, or nothing.
  bool make_child(int parent, std::size_t action, MotionPrimitive& primitive, MotionPrimitive& stopping) {
    auto p = library_.primitive(end_state(parent), action, grid_);
    if (!p) {
      ++stats.rejected_unavailable;
      return false;
    }
    if (!checker_.primitive_free(*p)) {
      ++stats.rejected_collision;
      return false;
    }
    MotionPrimitive stop = library_.stopping(p->end());
    if (!checker_.primitive_free(stop)) {
      ++stats.rejected_collision;
      return false;
    }
    if (nodes_[parent].depth == 0 && filter_ && !filter_(*p, stop)) {
      ++stats.rejected_filter;
      return false;
    }
    primitive = std::move(*p);
    stopping = std::move(stop);
    return true;
  }

  /// counted_ := the voxels counted along the path root..n.
  void count_path(int n) {
    counted_.clear();
    for (int a = n; a > 0; a = nodes_[a].parent) {
      for (std::uint32_t i : nodes_[a].newly) counted_.insert(i);
    }
  }

  /// Adds the child of @p parent for @p action (valid, checked); evaluates its reward.
  int add_child(int parent, std::size_t action, MotionPrimitive primitive, MotionPrimitive stopping) {
    Node child;
    child.parent = parent;
    child.action = action;
    child.depth = nodes_[parent].depth + 1;
    child.primitive = std::move(primitive);
    child.stopping = std::move(stopping);
    count_path(parent);
    const double r = reward_.along(child.primitive, counted_, &child.newly);
    child.path_return = nodes_[parent].path_return + r;
    nodes_.push_back(std::move(child));
    const int index = static_cast<int>(nodes_.size()) - 1;
    nodes_[parent].children.push_back(index);
    ++stats.nodes;
    consider(index);
    return index;
  }

  [[nodiscard]] std::vector<std::size_t> actions_to(int n) const {
    std::vector<std::size_t> out;
    for (int a = n; a > 0; a = nodes_[a].parent) out.push_back(nodes_[a].action);
    std::reverse(out.begin(), out.end());
    return out;
  }

  /// Keeps node @p n when its path beats the best: higher return, or equal and lexicographically smaller.
  void consider(int n) {
    const double r = nodes_[n].path_return;
    if (best_ >= 0 && r < nodes_[best_].path_return) return;
    if (best_ >= 0 && r == nodes_[best_].path_return && !(actions_to(n) < actions_to(best_))) return;
    best_ = n;
  }

  [[nodiscard]] Plan result() {
    Plan plan;
    stats.information = reward_.stats();
    plan.stats = stats;
    if (best_ < 0) {
      plan.stopping = library_.stopping(current_);
      plan.stopping_safe = checker_.primitive_free(plan.stopping);
      return plan;
    }
    plan.safe = true;
    plan.reward = nodes_[best_].path_return;
    plan.actions = actions_to(best_);
    int first = best_;
    for (int a = best_; a > 0; a = nodes_[a].parent) {
      plan.primitives.push_back(nodes_[a].primitive);
      first = a;
    }
    std::reverse(plan.primitives.begin(), plan.primitives.end());
    plan.stopping = nodes_[first].stopping;
    plan.stopping_safe = true;
    return plan;
  }

  const PlannerOptions& options_;
  const PrimitiveLibrary& library_;
  const occupancy::OccupancyGrid& grid_;
  CollisionChecker checker_;
  InformationReward reward_;
  CountedCells& counted_;
  const FirstDepthFilter& filter_;
  FlatState current_;
  std::vector<Node> nodes_;
  int best_ = -1;
  PlanStats stats;
};

std::vector<std::size_t> shuffled_actions(std::size_t count, std::mt19937_64& rng) {
  std::vector<std::size_t> order(count);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::shuffle(order.begin(), order.end(), rng);
  return order;
}

}  // namespace

void PlannerOptions::validate() const {
  limits.validate();
  library.validate(limits);
  collision.validate();
  sensor.validate();
  information.validate();
  if (!(std::isfinite(horizon) && horizon >= library.timing.duration)) {
    bad("horizon", "must be finite and at least one primitive's duration");
  }
  if (budget < 1) bad("budget", "must be >= 1");
  if (!(std::isfinite(exploration) && exploration >= 0.0)) bad("exploration", "must be finite and >= 0");
  if (!(std::isfinite(replan_period) && replan_period > 0.0 && replan_period <= library.timing.duration)) {
    bad("replan_period", "must lie in (0, primitive duration]");
  }
}

int PlannerOptions::depth() const {
  return std::max(1, static_cast<int>(std::floor(horizon / library.timing.duration + 1e-9)));
}

FlatState Plan::state_at(double t) const {
  if (primitives.empty()) return stopping.state_at(t);
  for (const MotionPrimitive& p : primitives) {
    if (t <= p.duration()) return p.state_at(t);
    t -= p.duration();
  }
  return primitives.back().end();
}

MctsPlanner::MctsPlanner(const PlannerOptions& options)
    : options_(options), library_((options.validate(), options.library), options.limits) {}

Plan MctsPlanner::plan(const occupancy::OccupancyGrid& grid, const FlatState& current, std::size_t budget,
                       std::uint64_t seed, const FirstDepthFilter& first_depth) {
  if (counted_.grid_size() != grid.size()) counted_ = CountedCells(grid.size());
  if (budget == 0) budget = options_.budget;
  const int max_depth = options_.depth();
  std::mt19937_64 rng(seed);
  Search s(options_, library_, grid, current, counted_, first_depth);
  s.nodes_[0].untried = shuffled_actions(library_.size(), rng);
  double scale = 0.0;  // best return seen (tree or rollout), normalises the UCT means

  for (std::size_t it = 0; it < budget && !s.nodes_[0].exhausted; ++it) {
    ++s.stats.iterations;
    // Selection: UCT among the children that are not exhausted, down to a node with untried actions.
    int n = 0;
    while (s.nodes_[n].untried.empty() && s.nodes_[n].depth < max_depth) {
      const Node& node = s.nodes_[n];
      const double log_n = std::log(std::max(1.0, node.visits));
      double best_score = -std::numeric_limits<double>::infinity();
      int pick = -1;
      for (int c : node.children) {
        const Node& child = s.nodes_[c];
        if (child.exhausted) continue;
        const double mean = child.visits > 0.0 ? child.total / child.visits / std::max(scale, 1e-12) : 1.0;
        const double score = mean + options_.exploration * std::sqrt(log_n / std::max(child.visits, 1e-12));
        if (score > best_score) {
          best_score = score;
          pick = c;
        }
      }
      if (pick < 0) break;  // cannot happen while n is not exhausted
      n = pick;
    }
    // Expansion: the next valid untried action (invalid ones are dropped on the way).
    if (s.nodes_[n].depth < max_depth) {
      while (!s.nodes_[n].untried.empty()) {
        const std::size_t action = s.nodes_[n].untried.back();
        s.nodes_[n].untried.pop_back();
        MotionPrimitive primitive, stopping;
        if (!s.make_child(n, action, primitive, stopping)) continue;
        n = s.add_child(n, action, std::move(primitive), std::move(stopping));
        if (s.nodes_[n].depth < max_depth) s.nodes_[n].untried = shuffled_actions(library_.size(), rng);
        break;
      }
    }
    s.update_exhausted(n, max_depth);
    // Rollout from n (counted_ holds the path's voxels after add_child; recount otherwise).
    double g = s.nodes_[n].path_return;
    if (options_.rollout && s.nodes_[n].depth < max_depth) {
      s.count_path(n);
      FlatState state = s.end_state(n);
      for (int d = s.nodes_[n].depth; d < max_depth; ++d) {
        bool moved = false;
        for (std::size_t action : shuffled_actions(library_.size(), rng)) {
          auto p = library_.primitive(state, action, grid);
          if (!p || !s.checker_.primitive_free(*p) ||
              !s.checker_.primitive_free(library_.stopping(p->end()))) {
            continue;
          }
          g += s.reward_.along(*p, counted_);
          state = p->end();
          ++s.stats.rollout_steps;
          moved = true;
          break;
        }
        if (!moved) break;
      }
    }
    scale = std::max(scale, g);
    // Backpropagation.
    for (int a = n; a >= 0; a = s.nodes_[a].parent) {
      s.nodes_[a].visits += 1.0;
      s.nodes_[a].total += g;
      if (a == 0) break;
    }
  }
  return s.result();
}

Plan MctsPlanner::exhaustive_plan(const occupancy::OccupancyGrid& grid, const FlatState& current, int depth,
                                  const FirstDepthFilter& first_depth) {
  if (counted_.grid_size() != grid.size()) counted_ = CountedCells(grid.size());
  if (depth <= 0) depth = options_.depth();
  Search s(options_, library_, grid, current, counted_, first_depth);
  // Depth-first over every action at every node.
  std::vector<std::pair<int, std::size_t>> stack;  // (node, next action to try)
  stack.emplace_back(0, 0);
  while (!stack.empty()) {
    auto& [n, next] = stack.back();
    if (s.nodes_[n].depth >= depth || next >= library_.size()) {
      stack.pop_back();
      continue;
    }
    const std::size_t action = next++;
    const int parent = n;
    MotionPrimitive primitive, stopping;
    if (!s.make_child(parent, action, primitive, stopping)) continue;
    const int child = s.add_child(parent, action, std::move(primitive), std::move(stopping));
    stack.emplace_back(child, 0);
  }
  s.stats.iterations = s.stats.nodes;
  return s.result();
}

}  // namespace speleo::planning
