/// @file replay_main.cpp
/// @brief The driver a fuzz target links when the compiler has no libFuzzer (the default GCC build): runs
/// every corpus file through LLVMFuzzerTestOneInput, then a bounded number of deterministic mutations of
/// each (bit flips, byte overwrites with boundary values, truncations, duplicated and deleted spans, inserted
/// bytes), seeded by the file's position so every run replays the same inputs.
///
///   fuzz_TARGET_replay [--mutations N] [--seed S] PATH...   (PATH: a file or a folder of files)
///
/// Exit 0 when every input returned; a target that breaks aborts the process (ctest reports the failure,
/// the input that broke it is printed first when SPELEO_FUZZ_VERBOSE is set).

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz_support.hpp"

namespace {

using Bytes = std::vector<std::uint8_t>;

struct XorShift {
  std::uint64_t s;
  std::uint64_t next() {
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    return s;
  }
  std::size_t below(std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(next() % n); }
};

Bytes mutate(const Bytes& in, XorShift& rng) {
  static constexpr std::uint8_t kInteresting[] = {0x00, 0x01, 0x7f, 0x80, 0xff, 0xfe, '0', '9',
                                                  '-',  '.',  'e',  ' ',  '\n', ':',  '[', ']',
                                                  '{',  '}',  '<',  '>',  '"',  '\0'};
  Bytes b = in;
  const int steps = 1 + static_cast<int>(rng.below(4));
  for (int i = 0; i < steps; ++i) {
    switch (rng.below(7)) {
      case 0:  // flip a bit
        if (!b.empty()) b[rng.below(b.size())] ^= static_cast<std::uint8_t>(1u << rng.below(8));
        break;
      case 1:  // overwrite a byte with a boundary value
        if (!b.empty()) b[rng.below(b.size())] = kInteresting[rng.below(sizeof kInteresting)];
        break;
      case 2:  // truncate
        b.resize(rng.below(b.size() + 1));
        break;
      case 3: {  // delete a span
        if (b.empty()) break;
        const std::size_t at = rng.below(b.size());
        const std::size_t n = 1 + rng.below(std::min<std::size_t>(16, b.size() - at));
        b.erase(b.begin() + static_cast<std::ptrdiff_t>(at), b.begin() + static_cast<std::ptrdiff_t>(at + n));
        break;
      }
      case 4: {  // duplicate a span
        if (b.empty()) break;
        const std::size_t at = rng.below(b.size());
        const std::size_t n = 1 + rng.below(std::min<std::size_t>(64, b.size() - at));
        const Bytes span(b.begin() + static_cast<std::ptrdiff_t>(at),
                         b.begin() + static_cast<std::ptrdiff_t>(at + n));
        b.insert(b.begin() + static_cast<std::ptrdiff_t>(rng.below(b.size() + 1)), span.begin(), span.end());
        break;
      }
      case 5:  // insert a byte
        b.insert(b.begin() + static_cast<std::ptrdiff_t>(rng.below(b.size() + 1)),
                 kInteresting[rng.below(sizeof kInteresting)]);
        break;
      default: {  // overwrite 4 bytes with a random word (sizes, counts, floats)
        if (b.size() < 4) break;
        const std::size_t at = rng.below(b.size() - 3);
        const std::uint32_t w = static_cast<std::uint32_t>(rng.next());
        std::memcpy(b.data() + at, &w, 4);
        break;
      }
    }
  }
  return b;
}

Bytes read_all(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "replay: cannot read %s\n", p.c_str());
    std::exit(2);
  }
  return Bytes(std::istreambuf_iterator<char>(in), {});
}

void run(const Bytes& b, const std::string& what) {
  if (std::getenv("SPELEO_FUZZ_VERBOSE") != nullptr) std::fprintf(stderr, "replay: %s\n", what.c_str());
  LLVMFuzzerTestOneInput(b.data(), b.size());
}

}  // namespace

int main(int argc, char** argv) {
  int mutations = 100;
  std::uint64_t seed = 0x5eed5eedULL;
  std::vector<std::filesystem::path> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--mutations" && i + 1 < argc) {
      mutations = std::atoi(argv[++i]);
    } else if (a == "--seed" && i + 1 < argc) {
      seed = std::strtoull(argv[++i], nullptr, 0);
    } else if (std::filesystem::is_directory(a)) {
      for (const auto& e : std::filesystem::directory_iterator(a))
        if (e.is_regular_file()) files.push_back(e.path());
    } else if (std::filesystem::is_regular_file(a)) {
      files.emplace_back(a);
    } else {
      std::fprintf(stderr, "replay: %s is neither a file nor a folder\n", a.c_str());
      return 2;
    }
  }
  if (files.empty()) {
    std::fprintf(stderr, "replay: no input files\n");
    return 2;
  }
  std::sort(files.begin(), files.end());
  std::size_t runs = 0;
  for (std::size_t f = 0; f < files.size(); ++f) {
    const Bytes original = read_all(files[f]);
    run(original, files[f].string());
    ++runs;
    XorShift rng{seed ^ (0x9e3779b97f4a7c15ULL * (f + 1))};
    for (int m = 0; m < mutations; ++m) {
      run(mutate(original, rng), files[f].string() + " mutation " + std::to_string(m));
      ++runs;
    }
  }
  std::printf("replayed %zu inputs (%zu files, %d mutations each)\n", runs, files.size(), mutations);
  return 0;
}
