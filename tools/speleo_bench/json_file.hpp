#pragma once
/// @file json_file.hpp
/// @brief One JSON file read whole, for the bench's readers of run folders (mission runs, explore trials).

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "speleo/io/atomic_file.hpp"
#include "speleo/io/read_error.hpp"

namespace speleo::bench {

/// @throws io::ReadError naming @p file when it cannot be read or is not JSON.
[[nodiscard]] inline nlohmann::json read_json_file(const std::filesystem::path& file) {
  const std::string text = io::read_file(file);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw io::ReadError(file, std::string("not JSON: ") + e.what());
  }
}

}  // namespace speleo::bench
