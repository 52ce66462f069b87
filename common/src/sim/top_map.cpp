#include "speleo/sim/top_map.hpp"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "speleo/io/atomic_file.hpp"

namespace speleo::sim {

Rgb8 RgbImage::at(int x, int y) const {
  const std::size_t i = 3 * (static_cast<std::size_t>(y) * width + x);
  return {rgb[i], rgb[i + 1], rgb[i + 2]};
}

void RgbImage::set(int x, int y, const Rgb8& c) {
  if (x < 0 || y < 0 || x >= width || y >= height) return;
  const std::size_t i = 3 * (static_cast<std::size_t>(y) * width + x);
  rgb[i] = c[0];
  rgb[i + 1] = c[1];
  rgb[i + 2] = c[2];
}

namespace {
void append_bytes(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::string*>(png_get_io_ptr(png));
  out->append(reinterpret_cast<const char*>(data), length);
}
void no_flush(png_structp) {}
}  // namespace

std::string encode_png(const RgbImage& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() != 3 * static_cast<std::size_t>(image.width) * image.height) {
    throw std::invalid_argument("png: image is empty or its size does not match its pixels");
  }
  std::string out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (png == nullptr || info == nullptr) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error("png: cannot create the encoder");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error("png: encoding failed");
  }
  png_set_write_fn(png, &out, append_bytes, no_flush);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < image.height; ++y) {
    png_write_row(png,
                  const_cast<png_bytep>(image.rgb.data() + 3 * static_cast<std::size_t>(y) * image.width));
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

void write_png(const std::filesystem::path& path, const RgbImage& image) {
  io::write_file_atomic(path, encode_png(image));
}

Eigen::Vector2i TopMap::to_pixel(const Eigen::Vector2d& xy) const {
  const int col = static_cast<int>(std::floor((xy.x() - min_xy.x()) / resolution_m));
  const int row = image.height - 1 - static_cast<int>(std::floor((xy.y() - min_xy.y()) / resolution_m));
  return {col, row};
}

Rgb8 height_colour(double z, double z_min, double z_max) {
  const double t = z_max > z_min ? std::clamp((z - z_min) / (z_max - z_min), 0.0, 1.0) : 0.5;
  // Blue -> cyan -> green -> yellow -> red.
  static constexpr double stops[5][3] = {
      {40, 60, 220}, {40, 200, 230}, {60, 200, 70}, {240, 220, 50}, {220, 50, 40}};
  const double s = t * 4.0;
  const int i = std::min(3, static_cast<int>(s));
  const double f = s - i;
  Rgb8 c;
  for (int k = 0; k < 3; ++k)
    c[static_cast<std::size_t>(k)] =
        static_cast<std::uint8_t>(std::lround(stops[i][k] + f * (stops[i + 1][k] - stops[i][k])));
  return c;
}

TopMap render_top_map(const TriangleMesh& mesh, const TopMapOptions& options) {
  if (mesh.empty()) throw std::invalid_argument("top map: the mesh has no triangles");
  if (!(options.resolution_m >= 0.0) || options.max_pixels < 16 || options.max_pixels > 16384 ||
      !(options.margin_m >= 0.0)) {
    throw std::invalid_argument("top map: resolution must be >= 0, max_pixels in 16..16384, margin >= 0");
  }
  const Aabb box = mesh.bounds();
  TopMap map;
  map.min_xy = box.min.head<2>() - Eigen::Vector2d::Constant(options.margin_m);
  const Eigen::Vector2d extent = box.size().head<2>() + Eigen::Vector2d::Constant(2.0 * options.margin_m);
  map.resolution_m = options.resolution_m > 0.0 ? options.resolution_m
                                                : std::max(extent.maxCoeff() / options.max_pixels, 1e-3);
  const double w = std::ceil(extent.x() / map.resolution_m), h = std::ceil(extent.y() / map.resolution_m);
  if (w > 16384 || h > 16384)
    throw std::invalid_argument("top map: more than 16384 pixels a side; raise resolution");
  map.image.width = std::max(1, static_cast<int>(w));
  map.image.height = std::max(1, static_cast<int>(h));
  map.z_min = box.min.z();
  map.z_max = box.max.z();
  const std::size_t n = static_cast<std::size_t>(map.image.width) * map.image.height;
  std::vector<float> lowest(n, std::numeric_limits<float>::infinity());
  const double res = map.resolution_m;
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    const Eigen::Vector3d a = mesh.corner(t, 0), b = mesh.corner(t, 1), c = mesh.corner(t, 2);
    const double area = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    if (std::abs(area) < 1e-12) continue;  // vertical: seen edge-on from above
    const double x0 = std::min({a.x(), b.x(), c.x()}), x1 = std::max({a.x(), b.x(), c.x()});
    const double y0 = std::min({a.y(), b.y(), c.y()}), y1 = std::max({a.y(), b.y(), c.y()});
    const int c0 = std::max(0, static_cast<int>(std::floor((x0 - map.min_xy.x()) / res)));
    const int c1 = std::min(map.image.width - 1, static_cast<int>(std::floor((x1 - map.min_xy.x()) / res)));
    const int r0 = std::max(0, static_cast<int>(std::floor((y0 - map.min_xy.y()) / res)));
    const int r1 = std::min(map.image.height - 1, static_cast<int>(std::floor((y1 - map.min_xy.y()) / res)));
    for (int r = r0; r <= r1; ++r) {
      const double py = map.min_xy.y() + (r + 0.5) * res;
      for (int col = c0; col <= c1; ++col) {
        const double px = map.min_xy.x() + (col + 0.5) * res;
        const double l1 = ((b.x() - px) * (c.y() - py) - (c.x() - px) * (b.y() - py)) / area;
        const double l2 = ((c.x() - px) * (a.y() - py) - (a.x() - px) * (c.y() - py)) / area;
        const double l3 = 1.0 - l1 - l2;
        if (l1 < 0 || l2 < 0 || l3 < 0) continue;
        const auto z = static_cast<float>(l1 * a.z() + l2 * b.z() + l3 * c.z());
        float& cell = lowest[static_cast<std::size_t>(map.image.height - 1 - r) * map.image.width + col];
        cell = std::min(cell, z);
      }
    }
  }
  map.image.rgb.assign(3 * n, 0);
  for (int y = 0; y < map.image.height; ++y) {
    for (int x = 0; x < map.image.width; ++x) {
      const float z = lowest[static_cast<std::size_t>(y) * map.image.width + x];
      map.image.set(x, y, std::isfinite(z) ? height_colour(z, map.z_min, map.z_max) : Rgb8{32, 32, 32});
    }
  }
  return map;
}

void draw_path(TopMap& map, const std::vector<Eigen::Vector3d>& points, const Rgb8& colour) {
  auto dot = [&](const Eigen::Vector2i& p, int radius, const Rgb8& c) {
    for (int dy = -radius; dy <= radius; ++dy)
      for (int dx = -radius; dx <= radius; ++dx) {
        if (dx * dx + dy * dy <= radius * radius) map.image.set(p.x() + dx, p.y() + dy, c);
      }
  };
  for (std::size_t i = 1; i < points.size(); ++i) {
    const Eigen::Vector2i p0 = map.to_pixel(points[i - 1].head<2>()), p1 = map.to_pixel(points[i].head<2>());
    const int steps = std::max(1, (p1 - p0).cwiseAbs().maxCoeff());
    for (int s = 0; s <= steps; ++s) {
      const Eigen::Vector2d q =
          p0.cast<double>() + (p1 - p0).cast<double>() * (static_cast<double>(s) / steps);
      dot(Eigen::Vector2i(static_cast<int>(std::lround(q.x())), static_cast<int>(std::lround(q.y()))), 1,
          colour);
    }
  }
  if (!points.empty()) {
    dot(map.to_pixel(points.front().head<2>()), 4, {40, 220, 40});
    dot(map.to_pixel(points.back().head<2>()), 4, {230, 30, 30});
  }
}

}  // namespace speleo::sim
