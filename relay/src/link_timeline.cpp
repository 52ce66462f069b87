/// @file link_timeline.cpp
/// @brief Up-time integral of a contact plan and its inverse.

#include "speleo/relay/link_timeline.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace speleo::relay {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}

LinkTimeline::LinkTimeline(const HopConfig& hop) : plan_(hop.contacts), bytes_per_s_(hop.rate_bps / 8.0) {
  for (const auto& w : plan_.windows) up_per_period_ += w.end_s - w.start_s;
}

bool LinkTimeline::up(double t) const {
  if (plan_.windows.empty()) return true;
  const double local = plan_.period_s > 0.0 ? t - std::floor(t / plan_.period_s) * plan_.period_s : t;
  for (const auto& w : plan_.windows) {
    if (local >= w.start_s && local < w.end_s) return true;
  }
  return false;
}

double LinkTimeline::next_up(double t) const {
  if (plan_.windows.empty() || up(t)) return t;
  if (plan_.period_s > 0.0) {
    const double base = std::floor(t / plan_.period_s) * plan_.period_s;
    for (int k = 0; k < 2; ++k) {
      for (const auto& w : plan_.windows) {
        const double s = base + k * plan_.period_s + w.start_s;
        if (s >= t) return s;
      }
    }
    return kInf;
  }
  for (const auto& w : plan_.windows) {
    if (w.start_s >= t) return w.start_s;
  }
  return kInf;
}

double LinkTimeline::uptime(double t) const {
  if (t <= 0.0) return 0.0;
  if (plan_.windows.empty()) return t;
  double whole = 0.0;
  double local = t;
  if (plan_.period_s > 0.0) {
    const double n = std::floor(t / plan_.period_s);
    whole = n * up_per_period_;
    local = t - n * plan_.period_s;
  }
  double acc = 0.0;
  for (const auto& w : plan_.windows) {
    if (local <= w.start_s) break;
    acc += std::min(local, w.end_s) - w.start_s;
  }
  return whole + acc;
}

double LinkTimeline::capacity_bytes(double t0, double t1) const {
  if (t1 <= t0) return 0.0;
  return (uptime(t1) - uptime(t0)) * bytes_per_s_;
}

double LinkTimeline::inverse_uptime(double target) const {
  if (target <= 0.0) return 0.0;
  if (plan_.windows.empty()) return target;
  double base = 0.0;
  double rem = target;
  if (plan_.period_s > 0.0) {
    double n = std::floor(target / up_per_period_);
    rem = target - n * up_per_period_;
    if (rem <= 0.0 && n > 0.0) {
      n -= 1.0;
      rem = up_per_period_;
    }
    base = n * plan_.period_s;
  }
  double acc = 0.0;
  for (const auto& w : plan_.windows) {
    const double len = w.end_s - w.start_s;
    if (acc + len >= rem) return base + w.start_s + (rem - acc);
    acc += len;
  }
  return kInf;
}

double LinkTimeline::finish_time(double t0, double wire_bytes) const {
  if (wire_bytes <= 0.0) return t0;
  const double start = next_up(t0);
  if (!std::isfinite(start)) return kInf;
  return std::max(start, inverse_uptime(uptime(start) + wire_bytes / bytes_per_s_));
}

}  // namespace speleo::relay
