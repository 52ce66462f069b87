// The coverage_log: mapping (speleo-bench explore --mode dds -> mission file -> each exploring robot).
#include "speleo/explore/coverage_log_yaml.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "speleo/io/read_error.hpp"
#include "speleo/io/yaml_fields.hpp"

namespace speleo::explore {
namespace {

CoverageLogOptions read(const std::string& text) {
  return read_coverage_log(io::yaml::Fields("m.yaml", YAML::Load(text), "coverage_log"));
}

std::string error_of(const std::string& text) {
  try {
    (void)read(text);
  } catch (const io::ReadError& e) {
    return e.what();
  }
  return "";
}

TEST(CoverageLogYaml, ReadsBackWhatItWritesBitForBit) {
  CoverageLogOptions o;
  o.lattice = {Eigen::Vector3d(-12.345678901234567, 0.1, -3.0000000000000004), Eigen::Vector3i(321, 87, 40),
               0.25};
  o.point_stride = 4;
  const CoverageLogOptions back = read(coverage_log_yaml(o));
  EXPECT_EQ(back.lattice.origin, o.lattice.origin);
  EXPECT_EQ(back.lattice.size, o.lattice.size);
  EXPECT_EQ(back.lattice.resolution_m, o.lattice.resolution_m);
  EXPECT_EQ(back.point_stride, 4);
}

TEST(CoverageLogYaml, NamesTheFileAndTheBadField) {
  const std::string size = error_of("{origin: [0, 0, 0], size: [10, 0, 3], resolution: 0.25}");
  EXPECT_NE(size.find("m.yaml"), std::string::npos) << size;
  EXPECT_NE(size.find("coverage_log.size"), std::string::npos) << size;
  const std::string res = error_of("{origin: [0, 0, 0], size: [10, 2, 3]}");
  EXPECT_NE(res.find("coverage_log.resolution"), std::string::npos) << res;
  const std::string extra = error_of("{origin: [0, 0, 0], size: [1, 1, 1], resolution: 1, stride: 2}");
  EXPECT_NE(extra.find("coverage_log.stride"), std::string::npos) << extra;
  const std::string half = error_of("{origin: [0, 0, 0], size: [1.5, 1, 1], resolution: 1}");
  EXPECT_NE(half.find("coverage_log.size"), std::string::npos) << half;
}

}  // namespace
}  // namespace speleo::explore
