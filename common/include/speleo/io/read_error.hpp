#pragma once
/// @file read_error.hpp
/// @brief The one exception type for bad outside input: it always names the file and the problem.

#include <filesystem>
#include <stdexcept>
#include <string>

namespace speleo::io {

/// what() reads "<file>: <field or element>: <problem>".
class ReadError : public std::runtime_error {
 public:
  ReadError(const std::filesystem::path& file, const std::string& problem)
      : std::runtime_error(file.string() + ": " + problem), file_(file) {}
  [[nodiscard]] const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
};

}  // namespace speleo::io
