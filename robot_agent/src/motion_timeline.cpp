/// @file motion_timeline.cpp
/// @brief The committed motion, evaluated at any team time.

#include "speleo/robot_agent/motion_timeline.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace speleo::robot_agent {

MotionTimeline::MotionTimeline(const planning::FlatState& start) {
  current_.rest = start;
  current_.rest.velocity.setZero();
  current_.rest.yaw_rate = 0.0;
  previous_ = current_;
}

void MotionTimeline::commit(const planning::MotionPrimitive& primitive,
                            const planning::MotionPrimitive& stopping) {
  Motion m;
  m.hover = false;
  m.primitive = primitive;
  m.stopping = stopping;
  m.rest = stopping.end();
  m.rest.velocity.setZero();
  m.rest.yaw_rate = 0.0;
  const std::lock_guard lock(mutex_);
  previous_ = std::move(current_);
  current_ = std::move(m);
}

planning::FlatState MotionTimeline::evaluate(const Motion& m, double t) {
  planning::FlatState s = m.rest;
  if (!m.hover) {
    const planning::MotionPrimitive& p = m.primitive;
    const planning::MotionPrimitive& q = m.stopping;
    if (t <= p.start().time) {
      s = p.start();
    } else if (t <= p.start().time + p.duration()) {
      s = p.state_at(t - p.start().time);
    } else if (t <= q.start().time + q.duration()) {
      s = q.state_at(t - q.start().time);
    }
  }
  s.time = t;
  return s;
}

planning::FlatState MotionTimeline::state_at(double t) const {
  const std::lock_guard lock(mutex_);
  if (!current_.hover && t < current_.primitive.start().time) return evaluate(previous_, t);
  return evaluate(current_, t);
}

double MotionTimeline::rest_time() const {
  const std::lock_guard lock(mutex_);
  if (current_.hover) return -std::numeric_limits<double>::infinity();
  return current_.stopping.start().time + current_.stopping.duration();
}

std::vector<planning::FlatState> sample_committed(const MotionTimeline& motion, double from, double step,
                                                  std::size_t max_states) {
  if (!(step > 0.0) || !std::isfinite(step))
    throw std::invalid_argument("sample_committed: step must be > 0");
  if (max_states == 0) throw std::invalid_argument("sample_committed: max_states must be >= 1");
  std::vector<planning::FlatState> out;
  const double rest = motion.rest_time();
  // k-th sample at from + k step (no accumulated rounding), strictly before the rest time.
  for (std::size_t k = 0; out.size() + 1 < max_states; ++k) {
    const double t = from + static_cast<double>(k) * step;
    if (!(t < rest)) break;
    out.push_back(motion.state_at(t));
  }
  out.push_back(motion.state_at(std::max(from, rest)));  // where it comes to rest (and hovers)
  return out;
}

}  // namespace speleo::robot_agent
