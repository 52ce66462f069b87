cmake_minimum_required(VERSION 3.25)
# C is required: find_package(PCL ... io) reaches VTK's MPI::MPI_C (see ../shared/PLATFORM.md).
project(speleo VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Where the real data made outside this project lives (never copied into the repository).
set(SPELEO_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder with outside data (caves/, scans/); tests needing it skip when absent")
option(SPELEO_BUILD_TESTS "Build the test suite" ON)
option(SPELEO_NATIVE "Compile for this machine's CPU (-march=native)" OFF)

add_library(speleo_warnings INTERFACE)
target_compile_options(speleo_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-psabi)
if(SPELEO_NATIVE)
  target_compile_options(speleo_warnings INTERFACE -march=native)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(PNG REQUIRED)

add_subdirectory(common)
add_subdirectory(tools)

if(SPELEO_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
