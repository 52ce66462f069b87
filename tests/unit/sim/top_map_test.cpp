#include "speleo/sim/top_map.hpp"

#include <gtest/gtest.h>

#include "speleo/sim/primitives.hpp"

namespace speleo::sim {
namespace {

TEST(TopMap, ColoursTheLowestSurfaceAndPlacesNorthUp) {
  // A low floor (z = 0) over x 0..4 and a high floor (z = 3) over x 6..10, both y 0..2, and a roof at z = 5
  // over everything, which the lowest-surface rule must not show.
  TriangleMesh m;
  auto quad = [&](double x0, double x1, double y0, double y1, double z) {
    m.add_triangle({x0, y0, z}, {x1, y0, z}, {x1, y1, z});
    m.add_triangle({x0, y0, z}, {x1, y1, z}, {x0, y1, z});
  };
  quad(0, 4, 0, 2, 0);
  quad(6, 10, 0, 2, 3);
  quad(0, 10, 0, 2, 5);
  TopMapOptions o;
  o.resolution_m = 0.1;
  o.margin_m = 1.0;
  const TopMap map = render_top_map(m, o);
  EXPECT_EQ(map.image.width, 120);
  EXPECT_EQ(map.image.height, 40);
  EXPECT_EQ(map.image.at(map.to_pixel({2, 1}).x(), map.to_pixel({2, 1}).y()), height_colour(0, 0, 5));
  EXPECT_EQ(map.image.at(map.to_pixel({8, 1}).x(), map.to_pixel({8, 1}).y()), height_colour(3, 0, 5));
  EXPECT_EQ(map.image.at(map.to_pixel({5, 1}).x(), map.to_pixel({5, 1}).y()), height_colour(5, 0, 5));
  EXPECT_EQ(map.image.at(map.to_pixel({-0.5, 1}).x(), map.to_pixel({-0.5, 1}).y()), (Rgb8{32, 32, 32}));
  // North up: larger y is a smaller row.
  EXPECT_LT(map.to_pixel({2, 1.9}).y(), map.to_pixel({2, 0.1}).y());
  TopMap with_path = map;
  draw_path(with_path, {{1, 1, 0}, {9, 1, 0}});
  EXPECT_EQ(with_path.image.at(map.to_pixel({5, 1}).x(), map.to_pixel({5, 1}).y()), (Rgb8{255, 255, 255}));
  const std::string png = encode_png(map.image);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  EXPECT_THROW((void)render_top_map(TriangleMesh{}), std::invalid_argument);
}

TEST(TopMap, HeightRampRunsBlueToRed) {
  const Rgb8 low = height_colour(0, 0, 1), high = height_colour(1, 0, 1);
  EXPECT_GT(low[2], low[0]);
  EXPECT_GT(high[0], high[2]);
  EXPECT_EQ(height_colour(-5, 0, 1), low);
  EXPECT_EQ(height_colour(7, 0, 1), high);
}

}  // namespace
}  // namespace speleo::sim
