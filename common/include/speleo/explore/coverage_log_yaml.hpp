#pragma once
/// @file coverage_log_yaml.hpp
/// @brief The `coverage_log:` mapping of an exploring robot (speleo-robot's explore input, a mission's
/// top level): the ground-truth lattice whose voxels the robot records as its own rays observe them
/// (observed_voxels.hpp), for `speleo-bench explore --mode dds`.
///
/// ```yaml
/// coverage_log: {origin: [x, y, z], size: [nx, ny, nz], resolution: 0.25, point_stride: 4}
/// ```
/// point_stride: every point_stride-th valid point of a frame is a ray (the fast mode's pixel_stride^2).

#include <string>

#include "speleo/explore/observed_voxels.hpp"

namespace speleo::io::yaml {
class Fields;
}  // namespace speleo::io::yaml

namespace speleo::explore {

struct CoverageLogOptions {
  CoverageLattice lattice;
  int point_stride = 4;
};

/// @throws io::ReadError naming the file and the field.
[[nodiscard]] CoverageLogOptions read_coverage_log(const io::yaml::Fields& fields);

/// The mapping in flow style, read back by read_coverage_log to the same values.
[[nodiscard]] std::string coverage_log_yaml(const CoverageLogOptions& options);

}  // namespace speleo::explore
