#pragma once
/// @file hot_clones.hpp
/// @brief SPELEO_HOT_CLONES: compile a hot loop twice, for AVX2 and for the baseline; the loader picks
/// one at start-up (GCC function multi-versioning), so one binary is fast on new CPUs and runs on old.

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define SPELEO_HOT_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define SPELEO_HOT_CLONES
#endif
