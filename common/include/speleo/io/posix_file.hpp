#pragma once
/// @file posix_file.hpp
/// @brief Small helpers for the append-only record files (the mothership's journal, the robots' outbox) that
/// write through POSIX file descriptors.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

namespace speleo::io {

/// Writes all @p n bytes to @p fd, retrying short writes and EINTR. false (errno set) on any other error.
[[nodiscard]] bool write_all(int fd, const std::uint8_t* data, std::size_t n);

/// "PATH: STEP: strerror(errno)", for the error of a failed system call on @p path.
[[nodiscard]] std::string sys_error(const std::filesystem::path& path, const std::string& step);

}  // namespace speleo::io
