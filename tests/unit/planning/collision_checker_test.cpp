#include "speleo/planning/collision_checker.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "planning_test_grids.hpp"
#include "speleo/planning/primitive_library.hpp"

namespace speleo::planning {
namespace {

class CollisionCheckerTest : public ::testing::TestWithParam<UnknownPolicy> {};

TEST_P(CollisionCheckerTest, AgreesWithBruteForceAtRandomPositions) {
  occupancy::OccupancyGrid grid = test::make_grid({48, 40, 24}, 0.1, Eigen::Vector3d(0.3, -0.2, 0.1));
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (double radius : {0.12, 0.3, 0.5}) {
    // Obstacles and unknown voxels sparse enough that about half the spheres are clear.
    const double in_sphere = 4.19 * std::pow(radius / 0.1, 3);
    test::randomise(grid, 1.0 - 0.7 / in_sphere, 0.35 / in_sphere, 21);
    CollisionOptions o;
    o.radius = radius;
    o.unknown = GetParam();
    const CollisionChecker checker(grid, o);
    int free = 0, blocked = 0;
    for (int i = 0; i < 3000; ++i) {
      // Positions reach past the window's edge so that the outside rule is exercised.
      const Eigen::Vector3d p = grid.centre() + Eigen::Vector3d(2.6 * u(rng), 2.2 * u(rng), 1.4 * u(rng));
      const bool fast = checker.position_free(p);
      ASSERT_EQ(fast, test::brute_free(grid, p, o)) << "radius " << radius << " at " << p.transpose();
      (fast ? free : blocked)++;
    }
    EXPECT_GT(free, 100) << radius;
    EXPECT_GT(blocked, 100) << radius;
  }
}

TEST_P(CollisionCheckerTest, PrimitiveCheckAgreesWithBruteForceOverEverySample) {
  occupancy::OccupancyGrid grid = test::make_grid({100, 100, 30}, 0.1);
  test::randomise(grid, 0.9996, 0.0002, 33);
  const PrimitiveLibrary library;
  CollisionOptions o;
  o.unknown = GetParam();
  const CollisionChecker checker(grid, o);
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int clear = 0, hit = 0;
  for (int trial = 0; trial < 20; ++trial) {
    FlatState start;
    start.position = Eigen::Vector3d(1.5 * u(rng), 1.5 * u(rng), 0.2 * u(rng));
    start.yaw = M_PI * u(rng);
    start.velocity = Eigen::Vector3d(u(rng), u(rng), 0.1 * u(rng));
    for (const Action& a : library.actions()) {
      for (const MotionPrimitive& p : {library.unchecked(start, a), library.stopping(start)}) {
        std::optional<std::size_t> brute;
        for (std::size_t i = 0; i < p.samples().size() && !brute; ++i) {
          if (!test::brute_free(grid, p.samples()[i].position, o)) brute = i;
        }
        ASSERT_EQ(checker.first_collision(p), brute);
        (brute ? hit : clear)++;
      }
    }
  }
  EXPECT_GT(clear, 20);
  EXPECT_GT(hit, 20);
}

INSTANTIATE_TEST_SUITE_P(Policies, CollisionCheckerTest,
                         ::testing::Values(UnknownPolicy::free, UnknownPolicy::occupied),
                         [](const auto& info) {
                           return info.param == UnknownPolicy::free ? "UnknownFree" : "UnknownOccupied";
                         });

TEST(CollisionChecker, KnownWallBlocksOnlyWithinTheRadius) {
  occupancy::OccupancyGrid grid = test::make_grid({60, 60, 30}, 0.1);
  test::fill(grid, test::kFree, [](const Eigen::Vector3d&) { return true; });
  test::fill(grid, test::kOccupied,
             [](const Eigen::Vector3d& c) { return c.x() > 1.0; });  // centres 1.05, ...
  CollisionOptions o;
  o.radius = 0.5;
  const CollisionChecker checker(grid, o);
  EXPECT_TRUE(checker.position_free({0.54, 0.0, 0.0}));   // nearest centre 0.51 away
  EXPECT_FALSE(checker.position_free({0.56, 0.0, 0.0}));  // 0.49 away
  EXPECT_FALSE(checker.position_free({0.0, 2.9, 0.0}));   // sphere leaves the window
}

}  // namespace
}  // namespace speleo::planning
