#include "speleo/explore/coverage_log_yaml.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "speleo/io/yaml_fields.hpp"

namespace speleo::explore {

CoverageLogOptions read_coverage_log(const io::yaml::Fields& f) {
  f.only({"origin", "size", "resolution", "point_stride"});
  CoverageLogOptions o;
  const std::vector<double> origin = f.numbers("origin", 3, 3);
  const std::vector<double> size = f.numbers("size", 3, 3);
  for (int i = 0; i < 3; ++i) {
    o.lattice.origin[i] = origin[static_cast<std::size_t>(i)];
    const double n = size[static_cast<std::size_t>(i)];
    if (!(n >= 1.0 && n <= 1e6 && std::floor(n) == n)) f.fail("size", "expected 3 whole numbers in [1, 1e6]");
    o.lattice.size[i] = static_cast<int>(n);
  }
  o.lattice.resolution_m = f.number("resolution", 0.0, 0.01, 10.0, true);
  o.point_stride = static_cast<int>(f.integer("point_stride", o.point_stride, 1, 1024));
  try {
    o.lattice.validate();
  } catch (const std::invalid_argument& e) {
    f.fail("size", e.what());
  }
  return o;
}

std::string coverage_log_yaml(const CoverageLogOptions& o) {
  char buf[320];
  const CoverageLattice& l = o.lattice;
  std::snprintf(buf, sizeof buf,
                "{origin: [%.17g, %.17g, %.17g], size: [%d, %d, %d], resolution: %.17g, point_stride: %d}",
                l.origin.x(), l.origin.y(), l.origin.z(), l.size.x(), l.size.y(), l.size.z(), l.resolution_m,
                o.point_stride);
  return buf;
}

}  // namespace speleo::explore
