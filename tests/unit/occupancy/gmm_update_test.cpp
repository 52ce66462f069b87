#include "speleo/occupancy/gmm_update.hpp"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace speleo::occupancy {
namespace {

constexpr double kWallX = 3.05;  // a voxel centre at 0.1 m: the wall's samples stay in one layer
constexpr double kHalfWidth = 1.0;

/// A flat wall x = kWallX, |y|, |z| <= kHalfWidth, tiled by thin discs (normal std 4 mm, in-plane 8 cm).
gmm::GaussianMixture planar_wall(std::uint32_t support) {
  std::vector<gmm::Gaussian> components;
  const int n = 10;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      gmm::Gaussian g;
      g.weight = 1.0f / (n * n);
      g.mean = Eigen::Vector3f(static_cast<float>(kWallX), static_cast<float>(-0.9 + 0.2 * i),
                               static_cast<float>(-0.9 + 0.2 * j));
      g.cov = Eigen::Vector3f(0.004f * 0.004f, 0.08f * 0.08f, 0.08f * 0.08f).asDiagonal();
      components.push_back(g);
    }
  }
  return gmm::GaussianMixture(components, support);
}

OccupancyGridOptions grid_options() {
  OccupancyGridOptions o;
  o.resolution = 0.1;
  o.dims = {64, 48, 48};
  o.centre = {2.0, 0.0, 0.0};
  return o;
}

struct WallCheck {
  std::size_t wall = 0, wall_occupied = 0;
  std::size_t front = 0, front_free = 0, front_occupied = 0;
  std::size_t behind_known = 0;
};

/// Classifies voxels of the grid against the wall seen from @p origin, all in the wall's frame via
/// @p to_wall (grid frame -> wall frame).
WallCheck check_wall(const OccupancyGrid& grid, const Eigen::Vector3d& origin,
                     const geometry::Pose& to_wall) {
  WallCheck c;
  const Eigen::Vector3d o = to_wall.apply(origin);
  for (std::uint32_t i = 0; i < grid.size(); ++i) {
    const Eigen::Vector3d p = to_wall.apply(grid.voxel_centre(i));
    const Occupancy occ = grid.occupancy(i);
    if (std::abs(p.x() - kWallX) < 0.02 && std::abs(p.y()) < 0.75 && std::abs(p.z()) < 0.75) {
      ++c.wall;
      c.wall_occupied += occ == Occupancy::occupied;
    }
    // Inside the cone from the sensor to the wall's central part, well in front of it.
    const double s = (kWallX - o.x()) / (p.x() - o.x());
    if (p.x() - o.x() > 0.3 && p.x() < kWallX - 0.35) {
      const Eigen::Vector3d on_wall = o + s * (p - o);
      if (std::abs(on_wall.y()) < 0.6 && std::abs(on_wall.z()) < 0.6) {
        ++c.front;
        c.front_free += occ == Occupancy::free;
        c.front_occupied += occ == Occupancy::occupied;
      }
    }
    if (p.x() > kWallX + 0.3 && occ != Occupancy::unknown) ++c.behind_known;
  }
  return c;
}

TEST(GmmUpdate, PlanarWallIsOccupiedAndTheSpaceBeforeItFree) {
  OccupancyGrid grid(grid_options());
  std::mt19937_64 rng(1);
  const GmmUpdateStats s = update_from_gmm(grid, planar_wall(40000), Eigen::Vector3d::Zero(), rng);
  EXPECT_EQ(s.points_sampled, 40000u);
  EXPECT_EQ(s.insert.rays, 40000u);
  const WallCheck c = check_wall(grid, Eigen::Vector3d::Zero(), geometry::Pose());
  EXPECT_EQ(c.wall, 14u * 14u);
  EXPECT_GE(c.wall_occupied, c.wall * 98 / 100) << c.wall_occupied << " of " << c.wall;
  EXPECT_GT(c.front, 500u);
  EXPECT_GE(c.front_free, c.front * 99 / 100) << c.front_free << " of " << c.front;
  EXPECT_EQ(c.front_occupied, 0u);
  EXPECT_EQ(c.behind_known, 0u);
}

TEST(GmmUpdate, PeerKeyframeIsMovedIntoTheGridFrame) {
  // The peer's map frame: the wall lies 3.05 m along its x; the peer sensor sits at its origin. The grid's
  // frame sees the peer frame rotated 90 degrees about z and shifted.
  const geometry::Pose peer_to_grid =
      geometry::Pose::from_xyz_rpy(0.4, -2.2, 0.1, 0.0, 0.0, 1.5707963267948966);
  gmm::KeyframeGmm keyframe{planar_wall(30000), geometry::Pose::from_xyz_rpy(0.0, 0.0, 0.0, 0.1, 0.2, 0.3)};
  OccupancyGridOptions o = grid_options();
  o.dims = {48, 64, 48};
  o.centre = {0.4, -0.2, 0.0};
  OccupancyGrid grid(o);
  std::mt19937_64 rng(2);
  const GmmUpdateStats s = update_from_keyframe(grid, keyframe, peer_to_grid, rng);
  EXPECT_EQ(s.points_sampled, 30000u);
  const WallCheck c = check_wall(grid, peer_to_grid.translation(), peer_to_grid.inverse());
  EXPECT_GE(c.wall_occupied, c.wall * 9 / 10) << c.wall_occupied << " of " << c.wall;
  EXPECT_GE(c.front_free, c.front * 98 / 100);
  EXPECT_EQ(c.behind_known, 0u);
}

TEST(GmmUpdate, CapsAndEmptyMixtures) {
  OccupancyGrid grid(grid_options());
  std::mt19937_64 rng(3);
  GmmUpdateOptions opt;
  opt.max_points = 500;
  EXPECT_EQ(update_from_gmm(grid, planar_wall(40000), Eigen::Vector3d::Zero(), rng, opt).points_sampled,
            500u);
  EXPECT_EQ(update_from_gmm(grid, planar_wall(0), Eigen::Vector3d::Zero(), rng).points_sampled, 0u);
  opt.points_without_support = 123;
  opt.max_points = 0;
  EXPECT_EQ(update_from_gmm(grid, planar_wall(0), Eigen::Vector3d::Zero(), rng, opt).points_sampled, 123u);
  EXPECT_EQ(update_from_gmm(grid, gmm::GaussianMixture(), Eigen::Vector3d::Zero(), rng).points_sampled, 0u);
  opt.max_range = 0.0;
  EXPECT_THROW((void)update_from_gmm(grid, planar_wall(10), Eigen::Vector3d::Zero(), rng, opt),
               std::invalid_argument);
}

TEST(GmmUpdate, MaxRangeLeavesAFarWallUnhit) {
  OccupancyGrid grid(grid_options());
  std::mt19937_64 rng(4);
  GmmUpdateOptions opt;
  opt.max_range = 2.0;
  const GmmUpdateStats s = update_from_gmm(grid, planar_wall(5000), Eigen::Vector3d::Zero(), rng, opt);
  EXPECT_EQ(s.insert.rays_truncated, 5000u);
  EXPECT_EQ(grid.counts()[2], 0u);
  EXPECT_GT(grid.counts()[1], 100u);
}

}  // namespace
}  // namespace speleo::occupancy
