#pragma once
/// @file progress_bar.hpp
/// @brief A one-line progress bar on stderr ("\r" updates on a terminal, one line per step otherwise).

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <string>

namespace speleo::bench {

class ProgressBar {
 public:
  ProgressBar(std::size_t total, bool enabled) : total_(total), enabled_(enabled), tty_(isatty(2) != 0) {}
  void step(const std::string& what) {
    ++done_;
    if (!enabled_) return;
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(kWidth * std::min(done_, total_) / std::max<std::size_t>(total_, 1));
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.resize(kWidth, '.');
    std::fprintf(stderr, "%s[%s] %3zu/%zu %-40s%s", tty_ ? "\r" : "", bar.c_str(), done_, total_,
                 what.c_str(), tty_ ? "" : "\n");
    if (tty_ && done_ >= total_) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  std::size_t total_, done_ = 0;
  bool enabled_, tty_;
};

}  // namespace speleo::bench
