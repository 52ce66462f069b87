#include "speleo/sim/procedural_cave.hpp"

#include <gtest/gtest.h>

#include <map>
#include <random>
#include <utility>

#include "speleo/io/read_error.hpp"
#include "speleo/sim/ray_scene.hpp"

namespace speleo::sim {
namespace {

ProceduralCaveOptions small_cave(std::uint64_t seed) {
  ProceduralCaveOptions o;
  o.seed = seed;
  o.length_m = 80.0;
  o.branches = 2;
  o.chambers = 1;
  return o;
}

TEST(ProceduralCave, SameSeedSameMeshOtherSeedOtherMesh) {
  const World a = generate_cave(small_cave(3));
  const World b = generate_cave(small_cave(3));
  const World c = generate_cave(small_cave(4));
  ASSERT_GT(a.mesh.triangle_count(), 1000u);
  EXPECT_EQ(a.mesh.vertices, b.mesh.vertices);
  EXPECT_EQ(a.mesh.triangles, b.mesh.triangles);
  EXPECT_NE(a.mesh.vertices, c.mesh.vertices);
}

TEST(ProceduralCave, SurfaceIsClosedAndConsistentlyOriented) {
  const World w = generate_cave(small_cave(11));
  // Every directed edge a->b must be matched by one b->a: no boundary, no flipped triangle.
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
  for (const Triangle& t : w.mesh.triangles) {
    for (int i = 0; i < 3; ++i) {
      const std::uint32_t a = t[static_cast<std::size_t>(i)], b = t[static_cast<std::size_t>((i + 1) % 3)];
      if (a < b) {
        ++edges[{a, b}];
      } else {
        --edges[{b, a}];
      }
    }
  }
  std::size_t unmatched = 0;
  for (const auto& [edge, balance] : edges) unmatched += balance != 0 ? 1 : 0;
  EXPECT_EQ(unmatched, 0u) << "of " << edges.size() << " edges";
}

TEST(ProceduralCave, RaysFromEveryCentrelinePointHitWallsFacingThem) {
  const World w = generate_cave(small_cave(5));
  ASSERT_FALSE(w.interior_points.empty());
  EXPECT_EQ(w.interior_points.front(), Eigen::Vector3d::Zero());
  const RayScene scene(w.mesh);
  std::mt19937 rng(1);
  std::normal_distribution<double> n01;
  std::size_t rays = 0;
  for (const Eigen::Vector3d& p : w.interior_points) {
    for (int k = 0; k < 20; ++k) {
      const Eigen::Vector3d d = Eigen::Vector3d(n01(rng), n01(rng), n01(rng)).normalized();
      const auto hit = scene.intersect(p, d);
      ASSERT_TRUE(hit.has_value()) << "ray escaped from " << p.transpose() << " along " << d.transpose();
      // Triangles face the air: from inside, the first wall's normal points back at the ray.
      EXPECT_LT(w.mesh.triangle_normal(hit->triangle).dot(d), 0.0) << "from " << p.transpose();
      ++rays;
    }
  }
  EXPECT_GT(rays, 500u);
}

TEST(ProceduralCave, PassageWidthsStayInTheRequestedRange) {
  ProceduralCaveOptions o = small_cave(9);
  o.branches = 0;  // side rays at a junction would run down the other tunnel
  o.chambers = 0;
  o.min_width_m = 2.0;
  o.max_width_m = 6.0;
  o.roughness = 0.0;
  const World w = generate_cave(o);
  const RayScene scene(w.mesh);
  // Horizontal width across the passage at each centreline node (perpendicular to the local direction).
  double narrowest = 1e9, widest = 0.0;
  for (std::size_t i = 1; i + 1 < w.interior_points.size(); ++i) {
    const Eigen::Vector3d dir = w.interior_points[i + 1] - w.interior_points[i - 1];
    if (dir.norm() > 4.5) continue;  // across a tunnel boundary
    const Eigen::Vector3d side = Eigen::Vector3d(-dir.y(), dir.x(), 0.0).normalized();
    const auto l = scene.intersect(w.interior_points[i], side),
               r = scene.intersect(w.interior_points[i], -side);
    ASSERT_TRUE(l && r);
    const double width = l->t + r->t;
    narrowest = std::min(narrowest, width);
    widest = std::max(widest, width);
  }
  EXPECT_GT(narrowest, 2.0 * 0.8);  // surface-nets rounding and blending at junctions
  EXPECT_LT(widest, 6.0 * 1.6);
}

TEST(ProceduralCave, DefaultCaveIsLarge) {
  const World w = generate_cave();
  EXPECT_GT(w.mesh.triangle_count(), 50000u);
  EXPECT_GT(w.mesh.bounds().size().head<2>().norm(), 60.0);
  // 300 m of centreline in 2 m steps, five tunnels.
  EXPECT_NEAR(static_cast<double>(w.interior_points.size()), 150.0 + 5.0, 6.0);
}

TEST(ProceduralCave, SpecParsingAndRoundTrip) {
  EXPECT_TRUE(is_procedural_spec("procedural"));
  EXPECT_TRUE(is_procedural_spec("procedural:seed=3"));
  EXPECT_FALSE(is_procedural_spec("procedural.world"));
  const ProceduralCaveOptions o =
      parse_procedural_spec("procedural:seed=3,length=250,branches=5,max_width=8");
  EXPECT_EQ(o.seed, 3u);
  EXPECT_EQ(o.length_m, 250.0);
  EXPECT_EQ(o.branches, 5);
  EXPECT_EQ(o.max_width_m, 8.0);
  EXPECT_EQ(o.min_width_m, 1.0);
  const ProceduralCaveOptions back = parse_procedural_spec(o.to_spec());
  EXPECT_EQ(back.to_spec(), o.to_spec());
  EXPECT_EQ(parse_procedural_spec("procedural").to_spec(), ProceduralCaveOptions{}.to_spec());
  for (const char* bad : {"procedural:seed", "procedural:colour=red", "procedural:length=abc",
                          "procedural:length=5", "procedural:seed=1.5", "procedural:max_width=0.7"}) {
    EXPECT_THROW((void)parse_procedural_spec(bad), io::ReadError) << bad;
  }
  try {
    (void)parse_procedural_spec("procedural:colour=red");
  } catch (const io::ReadError& e) {
    EXPECT_NE(std::string(e.what()).find("colour"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace speleo::sim
