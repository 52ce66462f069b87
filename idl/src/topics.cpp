/// @file topics.cpp
/// @brief Compile-time checks that the topic table agrees with the generated types.

#include "speleo/idl/topics.hpp"

#include "speleo/idl/speleo.h"

namespace speleo::idl {

static_assert(kIdlVersion == speleo::IDL_VERSION, "topics.hpp kIdlVersion must equal speleo.idl IDL_VERSION");

}  // namespace speleo::idl
