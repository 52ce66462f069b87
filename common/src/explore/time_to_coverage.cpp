#include "speleo/explore/time_to_coverage.hpp"

#include <array>
#include <cmath>
#include <stdexcept>

namespace speleo::explore {

std::optional<double> time_to_reach(const std::vector<CoverageSample>& curve, double level) {
  for (std::size_t i = 0; i < curve.size(); ++i) {
    if (curve[i].coverage < level) continue;
    if (i == 0) return curve[0].time;
    const CoverageSample& a = curve[i - 1];
    const CoverageSample& b = curve[i];
    const double f = (level - a.coverage) / (b.coverage - a.coverage);
    return a.time + f * (b.time - a.time);
  }
  return std::nullopt;
}

double t_quantile_975(std::size_t df) {
  static constexpr std::array<double, 30> kTable = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306,
                                                    2.262,  2.228, 2.201, 2.179, 2.160, 2.145, 2.131, 2.120,
                                                    2.110,  2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
                                                    2.060,  2.056, 2.052, 2.048, 2.045, 2.042};
  if (df == 0) throw std::invalid_argument("t_quantile_975: df must be >= 1");
  if (df <= kTable.size()) return kTable[df - 1];
  const double z = 1.959963984540054, n = static_cast<double>(df);
  const double z3 = z * z * z, z5 = z3 * z * z;
  return z + (z3 + z) / (4.0 * n) + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * n * n);
}

LevelSummary summarise(const std::vector<std::optional<double>>& times, double censor_at) {
  if (times.empty()) throw std::invalid_argument("summarise: no trials");
  LevelSummary s;
  s.trials = times.size();
  double sum = 0.0;
  for (const auto& t : times) {
    sum += t.value_or(censor_at);
    s.reached += t.has_value() ? 1 : 0;
  }
  const double n = static_cast<double>(times.size());
  s.mean = sum / n;
  if (times.size() >= 2) {
    double ss = 0.0;
    for (const auto& t : times) ss += (t.value_or(censor_at) - s.mean) * (t.value_or(censor_at) - s.mean);
    const double sd = std::sqrt(ss / (n - 1.0));
    s.ci95 = t_quantile_975(times.size() - 1) * sd / std::sqrt(n);
  }
  return s;
}

}  // namespace speleo::explore
