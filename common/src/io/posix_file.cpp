/// @file posix_file.cpp
/// @brief write_all and sys_error (posix_file.hpp).

#include "speleo/io/posix_file.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace speleo::io {

bool write_all(int fd, const std::uint8_t* data, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, data, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    data += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

std::string sys_error(const std::filesystem::path& path, const std::string& step) {
  return path.string() + ": " + step + ": " + std::strerror(errno);
}

}  // namespace speleo::io
