/// @file component_reducer.cpp
/// @brief Runnalls merge cost, moment-preserving merge, spatial hash (see component_reducer.hpp).

#include "speleo/mothership/component_reducer.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace speleo::mothership {
namespace {

constexpr std::int64_t kBias = 1 << 20;

[[nodiscard]] std::uint64_t pack(std::int64_t x, std::int64_t y, std::int64_t z) {
  const auto c = [](std::int64_t v) {
    return static_cast<std::uint64_t>(std::clamp<std::int64_t>(v + kBias, 0, 2 * kBias - 1));
  };
  return (c(z) << 42) | (c(y) << 21) | c(x);
}

}  // namespace

bool refresh_derived(MapComponent& c) {
  const Eigen::Matrix3d cov = c.cov.cast<double>();
  const Eigen::LLT<Eigen::Matrix3d> llt(cov);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::Matrix3d l = llt.matrixL();
  c.log_det = static_cast<float>(2.0 * (std::log(l(0, 0)) + std::log(l(1, 1)) + std::log(l(2, 2))));
  c.trace = static_cast<float>(cov.trace());
  return std::isfinite(c.log_det);
}

double merge_cost(const MapComponent& i, const MapComponent& j) {
  const double a = i.mass / (i.mass + j.mass);
  const double b = 1.0 - a;
  const Eigen::Vector3d d = (i.mean - j.mean).cast<double>();
  const Eigen::Matrix3d s =
      a * i.cov.cast<double>() + b * j.cov.cast<double>() + (a * b) * (d * d.transpose());
  const double det = s.determinant();
  if (!(det > 0.0)) return std::numeric_limits<double>::infinity();
  return 0.5 * (std::log(det) - a * static_cast<double>(i.log_det) - b * static_cast<double>(j.log_det));
}

void merge_into(MapComponent& i, const MapComponent& j) {
  const double m = i.mass + j.mass;
  const double a = i.mass / m;
  const double b = 1.0 - a;
  const Eigen::Vector3d mi = i.mean.cast<double>();
  const Eigen::Vector3d mj = j.mean.cast<double>();
  const Eigen::Vector3d d = mi - mj;
  const Eigen::Matrix3d s =
      a * i.cov.cast<double>() + b * j.cov.cast<double>() + (a * b) * (d * d.transpose());
  i.mean = (a * mi + b * mj).cast<float>();
  Eigen::Matrix3f cov = s.cast<float>();
  cov = 0.5f * (cov + cov.transpose()).eval();
  i.cov = cov;
  if (j.mass > i.mass) {
    i.keyframe = j.keyframe;
    i.robot_id = j.robot_id;
  }
  i.mass = m;
  i.merges += j.merges;
  (void)refresh_derived(i);  // a convex combination of PD matrices plus a PSD term stays PD
}

std::uint64_t ComponentReducer::cell_of(const Eigen::Vector3f& p) const {
  const double inv = 1.0 / options_.hash_cell_m;
  return pack(static_cast<std::int64_t>(std::floor(p.x() * inv)),
              static_cast<std::int64_t>(std::floor(p.y() * inv)),
              static_cast<std::int64_t>(std::floor(p.z() * inv)));
}

void ComponentReducer::move_cell(std::uint32_t index, std::uint64_t from, std::uint64_t to) {
  std::vector<std::uint32_t>& old_cell = cells_[from];
  const auto it = std::find(old_cell.begin(), old_cell.end(), index);
  if (it != old_cell.end()) old_cell.erase(it);  // keeps the order: the result must not depend on history
  cells_[to].push_back(index);
}

bool ComponentReducer::insert(std::vector<MapComponent>& components, MapComponent c) {
  c.cell = cell_of(c.mean);
  if (options_.enabled) {
    // The 2 x 2 x 2 cells nearest to the mean: they hold every mean within half a cell of it (the gate keeps
    // candidates closer than that for the covariances a keyframe carries; a farther one is only not merged).
    const double inv = 1.0 / options_.hash_cell_m;
    std::array<std::int64_t, 3> lo{};
    for (int a = 0; a < 3; ++a) {
      const double u = static_cast<double>(c.mean[a]) * inv;
      const double f = std::floor(u);
      lo[static_cast<std::size_t>(a)] = static_cast<std::int64_t>(f) - (u - f < 0.5 ? 1 : 0);
    }
    double best_cost = 0.0;
    std::int64_t best = -1;
    for (int n = 0; n < 8; ++n) {
      const auto found = cells_.find(pack(lo[0] + (n & 1), lo[1] + ((n >> 1) & 1), lo[2] + ((n >> 2) & 1)));
      if (found == cells_.end()) continue;
      for (const std::uint32_t k : found->second) {
        const MapComponent& e = components[k];
        if (e.keyframe == c.keyframe) continue;
        const float d2 = (e.mean - c.mean).squaredNorm();
        if (d2 > static_cast<float>(options_.max_mahalanobis) * (e.trace + c.trace)) continue;
        const double cost = merge_cost(e, c);
        if (cost <= options_.max_divergence &&
            (best < 0 || cost < best_cost || (cost == best_cost && k < best))) {
          best_cost = cost;
          best = k;
        }
      }
    }
    if (best >= 0) {
      MapComponent& e = components[static_cast<std::size_t>(best)];
      merge_into(e, c);
      const std::uint64_t cell = cell_of(e.mean);
      if (cell != e.cell) {
        move_cell(static_cast<std::uint32_t>(best), e.cell, cell);
        e.cell = cell;
      }
      return true;
    }
  }
  cells_[c.cell].push_back(static_cast<std::uint32_t>(components.size()));
  components.push_back(c);
  return false;
}

}  // namespace speleo::mothership
