# idl/: the wire types. fastddsgen generates C++ from speleo.idl into the build tree at build time;
# nothing generated is committed. Consumers include "speleo/idl/speleo.h" (the generated types),
# "speleo/idl/speleoPubSubTypes.h" (their TypeSupport) and "speleo/idl/topics.hpp" (names).
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(idl_file "${CMAKE_CURRENT_SOURCE_DIR}/speleo.idl")
set(gen_root "${CMAKE_CURRENT_BINARY_DIR}/generated")
set(gen_dir "${gen_root}/speleo/idl")
set(gen_srcs "${gen_dir}/speleo.cxx" "${gen_dir}/speleoPubSubTypes.cxx")
set(gen_hdrs "${gen_dir}/speleo.h" "${gen_dir}/speleoPubSubTypes.h")

add_custom_command(
  OUTPUT ${gen_srcs} ${gen_hdrs}
  COMMAND ${CMAKE_COMMAND} -E make_directory "${gen_dir}"
  # -cs: case-sensitive names (otherwise a struct named like an IDL keyword kills the tool).
  COMMAND ${FASTDDSGEN} -cs -replace -d "${gen_dir}" "${idl_file}"
  DEPENDS "${idl_file}"
  COMMENT "fastddsgen speleo.idl"
  VERBATIM)

file(GLOB idl_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
add_library(speleo_idl STATIC ${gen_srcs} ${gen_hdrs} ${idl_srcs})
target_include_directories(speleo_idl PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
# Generated headers are not ours to keep warning-free.
target_include_directories(speleo_idl SYSTEM PUBLIC "${gen_root}")
target_link_libraries(speleo_idl PUBLIC fastcdr fastrtps speleo::gmm speleo::geometry speleo::baselines)
set_target_properties(speleo_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_library(speleo::idl ALIAS speleo_idl)
