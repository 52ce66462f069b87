#pragma once
/// @file fuzz_support.hpp
/// @brief What the fuzz targets share: the libFuzzer entry point's signature, a per-process scratch file for
/// readers that take a path, and the rule for what a decoder may do with bad bytes.
///
/// A target calls one decoder of outside data on the input. A decoder may refuse the input only the way
/// it documents (io::ReadError, a failed result, std::invalid_argument where documented); anything else (an
/// unexpected exception, a crash, a sanitizer report, a broken invariant checked by the target) aborts.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace speleo::fuzz {

/// A file in this process's scratch folder (created on first use) named @p name.
inline std::filesystem::path scratch_path(const std::string& name) {
  static const std::filesystem::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::filesystem::path d =
        std::filesystem::path(tmp != nullptr ? tmp : "/tmp") / ("speleo-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir / name;
}

/// Writes the input to scratch_path(@p name) and returns that path.
inline std::filesystem::path write_scratch(const std::string& name, const std::uint8_t* data,
                                           std::size_t size) {
  const std::filesystem::path p = scratch_path(name);
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) {
    std::fprintf(stderr, "fuzz: cannot write %s\n", p.c_str());
    std::abort();
  }
  return p;
}

/// Aborts with @p why: a broken invariant is a finding, like a crash.
[[noreturn]] inline void fail(std::string_view why) {
  std::fprintf(stderr, "fuzz invariant broken: %.*s\n", static_cast<int>(why.size()), why.data());
  std::abort();
}

}  // namespace speleo::fuzz
