#pragma once
/// @file line_plot.hpp
/// @brief A small PNG line-plot writer (libpng, RGB, built-in 3x5 pixel font): enough for fidelity-vs-bytes
/// curves without a plotting dependency.

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace speleo::baselines {

struct PlotSeries {
  std::string label;  ///< drawn upper case in the legend
  std::array<std::uint8_t, 3> colour{0, 0, 0};
  std::vector<double> x, y;  ///< same length; drawn in this order, joined by lines, each point a marker
};

struct LinePlot {
  std::string title, x_label, y_label;  ///< upper-cased when drawn
  bool log_x = false;                   ///< log10 x axis (all x must be positive)
  std::vector<PlotSeries> series;
  int width = 720;
  int height = 480;
};

/// Renders @p plot and writes it to @p path as an 8-bit RGB PNG.
/// @throws std::runtime_error when the file cannot be written; std::invalid_argument on bad data.
void write_line_plot_png(const LinePlot& plot, const std::filesystem::path& path);

}  // namespace speleo::baselines
