include(GoogleTest)

# gtest_discover_tests(... PROPERTIES LABELS "a;b" TIMEOUT t) flattens the list: only "a" is kept and the
# rest (TIMEOUT included) turns into bogus property names. speleo_discover_tests sets the labels from a
# ctest include file over the discovered test list instead, so every label and the timeout hold.
#   speleo_discover_tests(TARGET LABELS a b ... [TIMEOUT seconds] [LOCK name])
# LOCK: a ctest RESOURCE_LOCK, so tests sharing it never run at the same time under ctest -j.
function(speleo_discover_tests target)
  cmake_parse_arguments(D "" "TIMEOUT;LOCK" "LABELS" ${ARGN})
  if(NOT D_TIMEOUT)
    set(D_TIMEOUT 600)
  endif()
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 TEST_LIST ${target}_TESTS
                       PROPERTIES TIMEOUT ${D_TIMEOUT})
  set(file "${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake")
  set(lock "")
  if(D_LOCK)
    set(lock " RESOURCE_LOCK ${D_LOCK}")
  endif()
  file(WRITE "${file}" "if(${target}_TESTS)\n  set_tests_properties(\${${target}_TESTS} PROPERTIES LABELS \"${D_LABELS}\"${lock})\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${file}")
endfunction()

# Support code shared by tests: locating outside data, temporary folders, running programs.
file(GLOB support_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp")
add_library(speleo_test_support STATIC ${support_srcs})
target_include_directories(speleo_test_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/support")
target_link_libraries(speleo_test_support PUBLIC GTest::gtest Eigen3::Eigen PRIVATE speleo_warnings)
target_compile_definitions(speleo_test_support PRIVATE
  SPELEO_DEFAULT_DATA_DIR="${SPELEO_DATA_DIR}"
  SPELEO_BINARY_DIR="${CMAKE_BINARY_DIR}"
  SPELEO_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# One test executable per folder under unit/ (and cli/), linking the libraries named here.
function(speleo_test_suite folder)
  cmake_parse_arguments(T "" "" "LIBS;LABELS" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp")
  if(NOT srcs)
    return()
  endif()
  string(REPLACE "/" "_" name "${folder}")
  add_executable(test_${name} ${srcs})
  target_link_libraries(test_${name} PRIVATE speleo_test_support GTest::gtest_main ${T_LIBS} speleo_warnings)
  speleo_discover_tests(test_${name} LABELS ${folder} ${T_LABELS})
endfunction()

speleo_test_suite(unit/geometry LIBS speleo::geometry)
speleo_test_suite(unit/sensors LIBS speleo::sensors)
speleo_test_suite(unit/gmm LIBS speleo::gmm speleo::sensors)
speleo_test_suite(unit/io LIBS speleo::io speleo::io_pcl)
# The io suite reads PCD files with PCL's own reader (and compresses with PCL's LZF) as the oracle for
# Speleo's decoders, so it links PCL itself.
find_package(PCL 1.13 REQUIRED COMPONENTS common io)
if(TARGET test_unit_io)
  target_include_directories(test_unit_io SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(test_unit_io PRIVATE ${PCL_LIBRARIES})
endif()
speleo_test_suite(unit/sim LIBS speleo::sim speleo::io)
speleo_test_suite(cli LIBS nlohmann_json::nlohmann_json speleo::io speleo::io_pcl)
if(TARGET test_cli)
  add_dependencies(test_cli speleo-gmm speleo-bench)
endif()

# Formatting is part of the suite: every C++ file under the source tree must match .clang-format.
find_program(CLANG_FORMAT clang-format)
if(CLANG_FORMAT)
  add_test(NAME clang_format_check
           COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh" "${CLANG_FORMAT}"
           WORKING_DIRECTORY "${CMAKE_SOURCE_DIR}")
  set_tests_properties(clang_format_check PROPERTIES LABELS "style")
endif()
if(TARGET test_unit_sim AND TARGET speleo-sim)
  add_dependencies(test_unit_sim speleo-sim)
endif()

# The occupancy suite compares against octomap::OcTree, so it alone links liboctomap.
find_package(octomap REQUIRED)
speleo_test_suite(unit/occupancy LIBS speleo::occupancy ${OCTOMAP_LIBRARIES})
if(TARGET test_unit_occupancy)
  target_include_directories(test_unit_occupancy SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
endif()

# Planning (issue 8): primitives, collision checks, CSQMI, MCTS, inter-robot checks.
speleo_test_suite(unit/planning LIBS speleo::planning speleo::io yaml-cpp)
# Robot agent pieces without DDS entities: the motion timeline, trajectories to and from the wire.
speleo_test_suite(unit/robot_agent LIBS speleo::robot_agent)
# LinkPacer (qos/, no DDS entities): pure timing computations.
speleo_test_suite(unit/qos LIBS speleo::qos)

# Exploration harness (issue 8, item 5): link model, coverage, time-to-coverage, the team, speleo-bench explore.
speleo_test_suite(unit/explore LIBS speleo::explore speleo::io nlohmann_json::nlohmann_json yaml-cpp)
if(TARGET test_unit_explore)
  add_dependencies(test_unit_explore speleo-bench)
endif()

# Integration suite: real processes over DDS (needs idl/, qos/, robot_agent/).
add_subdirectory(integration)

# Link pacing (issue 4, labels pacing and integration): the pacing option and the wire-cost model.
add_subdirectory(pacing)

# DDS Security (issue 9, label "security"): secured and unsecured probe processes.
add_subdirectory(security)

# Fuzz targets (issue 9, label "fuzz"): corpus replay with GCC, libFuzzer programs with SPELEO_FUZZ.
add_subdirectory(fuzz)

# Baselines of the paper's evaluation (OG, OctoMap, fidelity) and `speleo-bench evaluate` as a subprocess.
speleo_test_suite(unit/baselines LIBS speleo::baselines speleo::io speleo::sim nlohmann_json::nlohmann_json)
if(TARGET test_unit_baselines)
  add_dependencies(test_unit_baselines speleo-bench)
endif()

# Services (issues 5 and 6): each its own test executable, so each builds and runs on its own.
add_subdirectory(mothership)
add_subdirectory(relay)

# Multi-host harness and link faults (issue 9): processes in network namespaces (labels multihost, fault).
add_subdirectory(multihost)
