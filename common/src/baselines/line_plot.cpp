#include "speleo/baselines/line_plot.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include <png.h>

namespace speleo::baselines {
namespace {

/// 3x5 glyphs, one row per 3-bit group, most significant bit left.
struct Glyph {
  char c;
  std::array<std::uint8_t, 5> rows;
};
constexpr Glyph kFont[] = {
    {'0', {7, 5, 5, 5, 7}}, {'1', {2, 6, 2, 2, 7}}, {'2', {7, 1, 7, 4, 7}}, {'3', {7, 1, 7, 1, 7}},
    {'4', {5, 5, 7, 1, 1}}, {'5', {7, 4, 7, 1, 7}}, {'6', {7, 4, 7, 5, 7}}, {'7', {7, 1, 1, 1, 1}},
    {'8', {7, 5, 7, 5, 7}}, {'9', {7, 5, 7, 1, 7}}, {'A', {2, 5, 7, 5, 5}}, {'B', {6, 5, 6, 5, 6}},
    {'C', {7, 4, 4, 4, 7}}, {'D', {6, 5, 5, 5, 6}}, {'E', {7, 4, 6, 4, 7}}, {'F', {7, 4, 6, 4, 4}},
    {'G', {7, 4, 5, 5, 7}}, {'H', {5, 5, 7, 5, 5}}, {'I', {7, 2, 2, 2, 7}}, {'J', {1, 1, 1, 5, 7}},
    {'K', {5, 5, 6, 5, 5}}, {'L', {4, 4, 4, 4, 7}}, {'M', {5, 7, 7, 5, 5}}, {'N', {6, 5, 5, 5, 5}},
    {'O', {7, 5, 5, 5, 7}}, {'P', {7, 5, 7, 4, 4}}, {'Q', {7, 5, 5, 7, 1}}, {'R', {7, 5, 6, 5, 5}},
    {'S', {7, 4, 7, 1, 7}}, {'T', {7, 2, 2, 2, 2}}, {'U', {5, 5, 5, 5, 7}}, {'V', {5, 5, 5, 5, 2}},
    {'W', {5, 5, 7, 7, 5}}, {'X', {5, 5, 2, 5, 5}}, {'Y', {5, 5, 2, 2, 2}}, {'Z', {7, 1, 2, 4, 7}},
    {'.', {0, 0, 0, 0, 2}}, {'-', {0, 0, 7, 0, 0}}, {'+', {0, 2, 7, 2, 0}}, {'(', {1, 2, 2, 2, 1}},
    {')', {4, 2, 2, 2, 4}}, {'/', {1, 1, 2, 4, 4}}, {'=', {0, 7, 0, 7, 0}}, {':', {0, 2, 0, 2, 0}},
    {',', {0, 0, 0, 2, 4}}, {'%', {5, 1, 2, 4, 5}}, {'_', {0, 0, 0, 0, 7}},
};

class Canvas {
 public:
  Canvas(int w, int h) : w_(w), h_(h), px_(static_cast<std::size_t>(w) * h * 3, 255) {}
  void set(int x, int y, std::array<std::uint8_t, 3> c) {
    if (x < 0 || y < 0 || x >= w_ || y >= h_) return;
    auto* p = &px_[(static_cast<std::size_t>(y) * w_ + x) * 3];
    p[0] = c[0];
    p[1] = c[1];
    p[2] = c[2];
  }
  void rect(int x0, int y0, int x1, int y1, std::array<std::uint8_t, 3> c) {
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) set(x, y, c);
  }
  void line(double x0, double y0, double x1, double y1, std::array<std::uint8_t, 3> c, int thick = 1) {
    const int steps = static_cast<int>(std::max(std::fabs(x1 - x0), std::fabs(y1 - y0))) + 1;
    for (int i = 0; i <= steps; ++i) {
      const double t = static_cast<double>(i) / steps;
      const int x = static_cast<int>(std::lround(x0 + t * (x1 - x0)));
      const int y = static_cast<int>(std::lround(y0 + t * (y1 - y0)));
      rect(x - thick / 2, y - thick / 2, x + (thick - 1) / 2, y + (thick - 1) / 2, c);
    }
  }
  /// Text at scale @p s (each font pixel an s x s block); returns the width drawn.
  int text(int x, int y, const std::string& str, int s = 2, std::array<std::uint8_t, 3> c = {0, 0, 0}) {
    int cx = x;
    for (char ch : str) {
      const char u = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
      for (const Glyph& g : kFont) {
        if (g.c != u) continue;
        for (int r = 0; r < 5; ++r)
          for (int b = 0; b < 3; ++b)
            if (g.rows[static_cast<std::size_t>(r)] & (4 >> b))
              rect(cx + b * s, y + r * s, cx + b * s + s - 1, y + r * s + s - 1, c);
        break;
      }
      cx += 4 * s;
    }
    return cx - x;
  }
  [[nodiscard]] static int text_width(const std::string& str, int s = 2) {
    return static_cast<int>(str.size()) * 4 * s;
  }
  void write(const std::filesystem::path& path) const {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) throw std::runtime_error("cannot write " + path.string());
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!png || !info || setjmp(png_jmpbuf(png))) {
      png_destroy_write_struct(&png, &info);
      std::fclose(f);
      throw std::runtime_error("libpng failed writing " + path.string());
    }
    png_init_io(png, f);
    png_set_IHDR(png, info, static_cast<png_uint_32>(w_), static_cast<png_uint_32>(h_), 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < h_; ++y)
      png_write_row(png, const_cast<png_bytep>(&px_[static_cast<std::size_t>(y) * w_ * 3]));
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    if (std::fclose(f) != 0) throw std::runtime_error("cannot write " + path.string());
  }

 private:
  int w_, h_;
  std::vector<std::uint8_t> px_;
};

std::string tick_label(double v) {
  char buf[32];
  if (v != 0.0 && (std::fabs(v) >= 1e4 || std::fabs(v) < 1e-2))
    std::snprintf(buf, sizeof buf, "%.0e", v);
  else
    std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

void write_line_plot_png(const LinePlot& plot, const std::filesystem::path& path) {
  if (plot.width < 200 || plot.height < 150)
    throw std::invalid_argument("write_line_plot_png: image too small");
  double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
  for (const PlotSeries& s : plot.series) {
    if (s.x.size() != s.y.size())
      throw std::invalid_argument("write_line_plot_png: x and y differ in length");
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]) || (plot.log_x && s.x[i] <= 0.0))
        throw std::invalid_argument("write_line_plot_png: bad data point");
      const double x = plot.log_x ? std::log10(s.x[i]) : s.x[i];
      xmin = std::min(xmin, x);
      xmax = std::max(xmax, x);
      ymin = std::min(ymin, s.y[i]);
      ymax = std::max(ymax, s.y[i]);
    }
  }
  if (!std::isfinite(xmin)) xmin = 0, xmax = 1, ymin = 0, ymax = 1;
  if (plot.log_x) {
    xmin = std::floor(xmin);
    xmax = std::max(std::ceil(xmax), xmin + 1);
  } else if (xmax <= xmin) {
    xmax = xmin + 1;
  }
  // y from a rounded floor to a rounded ceiling (0.05 steps for values in [0, 1]).
  const double ystep = (ymax - ymin) > 0 ? std::pow(10.0, std::floor(std::log10(ymax - ymin))) / 2 : 0.05;
  ymin = std::floor(ymin / ystep) * ystep;
  ymax = std::ceil(ymax / ystep) * ystep;
  if (ymax <= ymin) ymax = ymin + ystep;

  Canvas c(plot.width, plot.height);
  const int left = 80, right = plot.width - 40, top = 40, bottom = plot.height - 50;
  auto px = [&](double x) { return left + (x - xmin) / (xmax - xmin) * (right - left); };
  auto py = [&](double y) { return bottom - (y - ymin) / (ymax - ymin) * (bottom - top); };
  const std::array<std::uint8_t, 3> grey{220, 220, 220}, black{0, 0, 0};
  // Grid and ticks.
  if (plot.log_x) {
    for (double e = xmin; e <= xmax + 1e-9; e += 1.0) {
      c.line(px(e), top, px(e), bottom, grey);
      const std::string l = tick_label(std::pow(10.0, e));
      c.text(static_cast<int>(px(e)) - Canvas::text_width(l) / 2, bottom + 8, l);
    }
  } else {
    for (int i = 0; i <= 5; ++i) {
      const double x = xmin + (xmax - xmin) * i / 5;
      c.line(px(x), top, px(x), bottom, grey);
      const std::string l = tick_label(x);
      c.text(static_cast<int>(px(x)) - Canvas::text_width(l) / 2, bottom + 8, l);
    }
  }
  const int yticks = static_cast<int>(std::lround((ymax - ymin) / ystep));
  const int yevery = std::max(1, yticks / 8);
  for (int i = 0; i <= yticks; i += yevery) {
    const double y = ymin + i * ystep;
    c.line(left, py(y), right, py(y), grey);
    const std::string l = tick_label(y);
    c.text(left - 8 - Canvas::text_width(l), static_cast<int>(py(y)) - 5, l);
  }
  c.line(left, bottom, right, bottom, black);
  c.line(left, top, left, bottom, black);
  c.text(left, 12, plot.title, 3);
  const std::string xl = plot.x_label + (plot.log_x ? " (LOG)" : "");
  c.text((left + right) / 2 - Canvas::text_width(xl) / 2, plot.height - 22, xl);
  c.text(4, top - 20, plot.y_label);
  // Series and legend.
  int legend_y = bottom - 8 - 18 * static_cast<int>(plot.series.size());
  for (const PlotSeries& s : plot.series) {
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      const double x = px(plot.log_x ? std::log10(s.x[i]) : s.x[i]), y = py(s.y[i]);
      if (i > 0) {
        const double x0 = px(plot.log_x ? std::log10(s.x[i - 1]) : s.x[i - 1]), y0 = py(s.y[i - 1]);
        c.line(x0, y0, x, y, s.colour, 2);
      }
      c.rect(static_cast<int>(x) - 3, static_cast<int>(y) - 3, static_cast<int>(x) + 3,
             static_cast<int>(y) + 3, s.colour);
    }
    const int lx = right - 12 - Canvas::text_width(s.label) - 24;
    c.rect(lx, legend_y + 1, lx + 16, legend_y + 8, s.colour);
    c.text(lx + 24, legend_y, s.label, 2, s.colour);
    legend_y += 18;
  }
  c.write(path);
}

}  // namespace speleo::baselines
