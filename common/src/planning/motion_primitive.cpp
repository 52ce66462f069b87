#include "speleo/planning/motion_primitive.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace speleo::planning {
namespace {

[[noreturn]] void bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument("planning: " + field + " " + why);
}

void positive(double v, const char* field) {
  if (!(std::isfinite(v) && v > 0.0)) bad(field, "must be finite and > 0, got " + std::to_string(v));
}

Eigen::Matrix3d yaw_rotation(double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  Eigen::Matrix3d r;
  r << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
  return r;
}

/// Smoothstep and its integral from 0 (both continued linearly / at 1 beyond x = 1).
double ramp(double x) {
  return x >= 1.0 ? 1.0 : x * x * (3.0 - 2.0 * x);
}
double ramp_integral(double x) {
  return x >= 1.0 ? 0.5 + (x - 1.0) : x * x * x * (1.0 - 0.5 * x);
}

constexpr double kEps = 1e-9;

}  // namespace

void MotionLimits::validate() const {
  positive(max_speed_xy, "max_speed_xy");
  positive(max_speed_unknown, "max_speed_unknown");
  positive(max_speed_z, "max_speed_z");
  positive(max_yaw_rate, "max_yaw_rate");
  positive(max_acceleration, "max_acceleration");
  positive(max_yaw_acceleration, "max_yaw_acceleration");
  if (max_speed_unknown > max_speed_xy) bad("max_speed_unknown", "must not exceed max_speed_xy");
}

bool Action::within(const MotionLimits& limits) const {
  return body_velocity.allFinite() && std::isfinite(yaw_rate) &&
         body_velocity.head<2>().norm() <= limits.max_speed_xy + kEps &&
         std::abs(body_velocity.z()) <= limits.max_speed_z + kEps &&
         std::abs(yaw_rate) <= limits.max_yaw_rate + kEps;
}

void PrimitiveTiming::validate() const {
  positive(duration, "duration");
  positive(sample_dt, "sample_dt");
  positive(min_ramp, "min_ramp");
}

MotionPrimitive MotionPrimitive::make(const FlatState& start, const Action& target,
                                      const MotionLimits& limits, const PrimitiveTiming& timing) {
  MotionPrimitive p = ramp_to(start, target, limits, timing);
  p.duration_ = timing.duration;
  p.sample(timing.sample_dt);
  return p;
}

MotionPrimitive MotionPrimitive::stopping(const FlatState& start, const MotionLimits& limits,
                                          const PrimitiveTiming& timing) {
  MotionPrimitive p = ramp_to(start, Action{}, limits, timing);
  p.stopping_ = true;
  p.duration_ = p.ramp_;
  p.sample(timing.sample_dt);
  return p;
}

MotionPrimitive MotionPrimitive::ramp_to(const FlatState& start, const Action& target,
                                         const MotionLimits& limits, const PrimitiveTiming& timing) {
  MotionPrimitive p;
  p.start_ = start;
  p.target_ = target;
  p.start_body_velocity_ = yaw_rotation(start.yaw).transpose() * start.velocity;
  const double dv = (target.body_velocity - p.start_body_velocity_).norm();
  const double dw = std::abs(target.yaw_rate - start.yaw_rate);
  p.ramp_ =
      std::max({timing.min_ramp, 1.5 * dv / limits.max_acceleration, 1.5 * dw / limits.max_yaw_acceleration});
  return p;
}

void MotionPrimitive::profile(double t, Eigen::Vector3d& body_velocity, double& yaw_rate, double& yaw) const {
  const double x = t / ramp_;
  const double r = ramp(x);
  body_velocity = start_body_velocity_ + r * (target_.body_velocity - start_body_velocity_);
  yaw_rate = start_.yaw_rate + r * (target_.yaw_rate - start_.yaw_rate);
  yaw = start_.yaw + start_.yaw_rate * t + (target_.yaw_rate - start_.yaw_rate) * ramp_ * ramp_integral(x);
}

Eigen::Vector3d MotionPrimitive::world_velocity(double t) const {
  Eigen::Vector3d vb;
  double w = 0.0, yaw = 0.0;
  profile(t, vb, w, yaw);
  return yaw_rotation(yaw) * vb;
}

void MotionPrimitive::sample(double sample_dt) {
  samples_.clear();
  samples_.reserve(static_cast<std::size_t>(std::ceil(duration_ / sample_dt)) + 1);
  samples_.push_back(start_);
  Eigen::Vector3d position = start_.position;
  Eigen::Vector3d v_a = world_velocity(0.0);
  double t = 0.0;
  while (t < duration_ - kEps) {
    const double t_b = std::min(duration_, t + sample_dt);
    const double h = t_b - t;
    const Eigen::Vector3d v_m = world_velocity(t + 0.5 * h);
    const Eigen::Vector3d v_b = world_velocity(t_b);
    position += (h / 6.0) * (v_a + 4.0 * v_m + v_b);
    FlatState s;
    Eigen::Vector3d vb;
    profile(t_b, vb, s.yaw_rate, s.yaw);
    s.position = position;
    s.velocity = v_b;
    s.time = start_.time + t_b;
    samples_.push_back(s);
    v_a = v_b;
    t = t_b;
  }
}

FlatState MotionPrimitive::state_at(double t) const {
  t = std::clamp(t, 0.0, duration_);
  // Whole sample intervals first (the stored samples), then one Simpson step over the remainder.
  const double sample_dt = samples_.size() > 1 ? samples_[1].time - start_.time : duration_;
  std::size_t k = sample_dt > 0.0 ? static_cast<std::size_t>(std::floor(t / sample_dt + kEps)) : 0;
  k = std::min(k, samples_.size() - 1);
  const FlatState& base = samples_[k];
  const double t0 = base.time - start_.time;
  const double h = t - t0;
  if (h <= kEps) return base;
  FlatState s;
  Eigen::Vector3d vb;
  profile(t, vb, s.yaw_rate, s.yaw);
  s.velocity = world_velocity(t);
  s.position = base.position + (h / 6.0) * (base.velocity + 4.0 * world_velocity(t0 + 0.5 * h) + s.velocity);
  s.time = start_.time + t;
  return s;
}

}  // namespace speleo::planning
