#pragma once
/// @file atomic_file.hpp
/// @brief Writes that never leave a half-written file: temp file in the same folder, fsync, rename.

#include <filesystem>
#include <string_view>

namespace speleo::io {

/// Replaces @p path with @p bytes atomically: the old file (if any) stays intact until the new one is
/// complete on disk. @throws std::runtime_error naming the file and the failing step (disk full, ...).
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

/// Reads a whole file. @throws std::runtime_error naming the file when it is missing or unreadable.
[[nodiscard]] std::string read_file(const std::filesystem::path& path);

}  // namespace speleo::io
