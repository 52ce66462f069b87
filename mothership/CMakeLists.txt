# mothership/: speleo-mothership (issue 5). Fusion in two libraries:
#  - speleo_mothership_core (speleo::mothership_core): no DDS. Options, global map and component reduction,
#    journal, map codec, exports. Unit tests and the benchmark link only this.
#  - speleo_mothership (speleo::mothership): the DDS service over it (keyframe and odometry readers, the
#    map-product writer for the relay). Uses common/, idl/ and qos/ only.
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(octomap REQUIRED)

set(core_names mothership_options component_reducer global_map journal fusion_core map_codec exporter)
set(core_srcs "")
foreach(n ${core_names})
  list(APPEND core_srcs "${CMAKE_CURRENT_SOURCE_DIR}/src/${n}.cpp")
endforeach()
add_library(speleo_mothership_core STATIC ${core_srcs})
target_include_directories(speleo_mothership_core PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_include_directories(speleo_mothership_core SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(speleo_mothership_core
  PUBLIC speleo::gmm speleo::geometry speleo::occupancy speleo::io nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp ${OCTOMAP_LIBRARIES} speleo_warnings)
add_library(speleo::mothership_core ALIAS speleo_mothership_core)

file(GLOB service_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/service/*.cpp")
if(service_srcs)
  add_library(speleo_mothership STATIC ${service_srcs})
  target_link_libraries(speleo_mothership PUBLIC speleo::mothership_core speleo::idl speleo::qos
                                          PRIVATE speleo_warnings)
  add_library(speleo::mothership ALIAS speleo_mothership)
  add_executable(speleo-mothership app/main.cpp)
  target_link_libraries(speleo-mothership PRIVATE speleo::mothership CLI11::CLI11 speleo_warnings)
endif()

# speleo-mothership-bench: fusion throughput, memory, reduction and fidelity (docs/benchmarks.md).
file(GLOB bench_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp")
if(bench_srcs)
  add_executable(speleo-mothership-bench ${bench_srcs})
  target_link_libraries(speleo-mothership-bench PRIVATE speleo::mothership_core speleo::sim speleo::baselines
                                                        CLI11::CLI11 speleo_warnings)
endif()

# Static HTTP server for the dashboard (speleo-mothership --serve): its own small library, no DDS, so its
# unit test builds alone.
add_library(speleo_static_server STATIC src/static_server.cpp)
target_include_directories(speleo_static_server PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(speleo_static_server PRIVATE nlohmann_json::nlohmann_json speleo_warnings)
add_library(speleo::static_server ALIAS speleo_static_server)
# The dashboard page (npm + esbuild into BUILD/mothership/dashboard/dist, when node and npm exist).
add_subdirectory(dashboard)
if(TARGET speleo-mothership)  # speleo-mothership --serve PORT: the dashboard, by default the build tree's page
  target_link_libraries(speleo-mothership PRIVATE speleo::static_server)
  target_compile_definitions(speleo-mothership PRIVATE
                             SPELEO_DASHBOARD_DIST="${CMAKE_CURRENT_BINARY_DIR}/dashboard/dist")
endif()
