#pragma once
/// @file hot_clones.hpp
/// @brief SPELEO_HOT_CLONES: compile a hot loop three times, for x86-64-v4 (AVX-512), x86-64-v3 (AVX2 +
/// FMA) and the baseline; the loader picks one at start-up (GCC function multi-versioning), so one binary
/// is fast on new CPUs and runs on old. (Plain "avx2" left FMA out: the v3 clone is ~10 % faster, the v4
/// clone's 16-lane loops another ~12 % on the E-step; docs/benchmarks.md "GMM fitting".)

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define SPELEO_HOT_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define SPELEO_HOT_CLONES
#endif
