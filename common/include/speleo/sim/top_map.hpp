#pragma once
/// @file top_map.hpp
/// @brief A top-down picture of a world: each pixel coloured by the height of the lowest surface over
/// it (the floor, for a cave), blue low to red high; dark grey where there is no surface. North (+y)
/// is up, east (+x) right. Optional flight paths drawn over it.

#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

#include <Eigen/Core>

#include "speleo/sim/triangle_mesh.hpp"

namespace speleo::sim {

using Rgb8 = std::array<std::uint8_t, 3>;

/// @brief 8-bit RGB image, row-major, row 0 at the top.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  ///< 3 * width * height

  [[nodiscard]] Rgb8 at(int x, int y) const;
  void set(int x, int y, const Rgb8& c);
};

/// Encodes as an 8-bit RGB PNG (libpng). @throws std::invalid_argument for an empty or inconsistent image.
[[nodiscard]] std::string encode_png(const RgbImage& image);
/// Writes encode_png() atomically. @throws std::runtime_error naming the file.
void write_png(const std::filesystem::path& path, const RgbImage& image);

struct TopMapOptions {
  double resolution_m = 0.0;  ///< metres per pixel; 0 = so that the longer side has max_pixels
  int max_pixels = 1024;
  double margin_m = 1.0;  ///< border around the world's box
};

/// @brief The picture and where it lies in the world.
struct TopMap {
  RgbImage image;
  double resolution_m = 0.0;
  Eigen::Vector2d min_xy = Eigen::Vector2d::Zero();  ///< world x, y of the image's bottom-left corner
  double z_min = 0.0, z_max = 0.0;                   ///< heights of the colour ramp's ends

  /// Pixel (column, row) holding world point @p xy (may lie outside the image).
  [[nodiscard]] Eigen::Vector2i to_pixel(const Eigen::Vector2d& xy) const;
};

/// @throws std::invalid_argument when the mesh is empty or the options are invalid.
[[nodiscard]] TopMap render_top_map(const TriangleMesh& mesh, const TopMapOptions& options = {});
/// Colour for height @p z on the map's ramp.
[[nodiscard]] Rgb8 height_colour(double z, double z_min, double z_max);
/// Draws a path (world points; z ignored) with @p colour, a green start dot and a red end dot.
void draw_path(TopMap& map, const std::vector<Eigen::Vector3d>& points, const Rgb8& colour = {255, 255, 255});

}  // namespace speleo::sim
