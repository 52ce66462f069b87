#pragma once
/// @file gmm_json.hpp
/// @brief MAP.json: a keyframe GMM as JSON, exactly this schema (no other fields):
///
///     {"support": N,
///      "pose": [tx, ty, tz, rx, ry, rz],
///      "components": [{"weight": w, "mean": [x, y, z], "cov": [xx, xy, xz, yy, yz, zz]}, ...]}
///
/// support is a non-negative integer that fits uint32 (points the GMM was learned from); pose is the sensor
/// pose's wire form (geometry::Pose::to_wire(): translation, then rotation vector in radians); cov is the
/// upper triangle of the symmetric covariance, row by row. Every number is a float32 value written as the
/// shortest decimal that reads back as the same double, so reading gives back the very same float32 bits.

#include <filesystem>
#include <string>
#include <string_view>

#include "speleo/gmm/keyframe.hpp"

namespace speleo::io {

/// @brief MAP.json text for @p kf: the three fields in schema order, one component per line.
/// @throws std::invalid_argument when the mixture is not valid (gmm::GaussianMixture::validate()), so that
/// everything written can be read back.
[[nodiscard]] std::string to_map_json(const gmm::KeyframeGmm& kf);

/// @brief Writes to_map_json(@p kf) to @p path atomically (io::write_file_atomic).
/// @throws std::invalid_argument as to_map_json; std::runtime_error naming the file when writing fails.
void write_map_json(const std::filesystem::path& path, const gmm::KeyframeGmm& kf);

/// @brief Parses MAP.json text; @p file only names the source in errors.
/// @throws io::ReadError naming @p file and the field, e.g. "components[3].cov: expected 6 numbers",
/// for invalid JSON, missing or unknown fields, wrong types, numbers that are not finite float32,
/// a support that is not a uint32, negative weights, weights not summing to 1 within 1e-3, and covariances
/// that are not positive definite.
[[nodiscard]] gmm::KeyframeGmm parse_map_json(std::string_view text, const std::filesystem::path& file);

/// @brief Reads and checks a MAP.json file.
/// @throws io::ReadError naming @p path: when it cannot be read, and for everything parse_map_json refuses.
[[nodiscard]] gmm::KeyframeGmm read_map_json(const std::filesystem::path& path);

}  // namespace speleo::io
