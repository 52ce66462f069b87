# Command-line tools over common/. Each tool's logic sits in its own folder; main.cpp stays thin.
find_package(CLI11 REQUIRED)

file(GLOB gmm_cli_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/speleo_gmm/*.cpp")
add_executable(speleo-gmm ${gmm_cli_srcs})
target_link_libraries(speleo-gmm PRIVATE speleo::io speleo::io_pcl speleo::gmm CLI11::CLI11 speleo_warnings)

file(GLOB bench_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/speleo_bench/*.cpp")
add_executable(speleo-bench ${bench_srcs})
# speleo::mission is deploy/mission's DDS-free mission-file parser (evaluate --mission reads the same file).
target_link_libraries(speleo-bench PRIVATE speleo::io speleo::io_pcl speleo::gmm speleo::sensors speleo::baselines
                                           speleo::sim speleo::mission speleo::explore CLI11::CLI11 speleo_warnings)
# explore --mode dds runs real missions: the robot and mothership executables by their build paths unless
# --robot-bin / --mothership-bin say otherwise.
target_compile_definitions(speleo-bench PRIVATE SPELEO_ROBOT_EXECUTABLE="$<TARGET_FILE:speleo-robot>"
                                                SPELEO_MOTHERSHIP_EXECUTABLE="$<TARGET_FILE:speleo-mothership>"
                                                SPELEO_NETNS_SCRIPT="${PROJECT_SOURCE_DIR}/deploy/netns/speleo-netns.sh")
add_dependencies(speleo-bench speleo-robot speleo-mothership)

file(GLOB sim_cli_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/speleo_sim/*.cpp")
if(sim_cli_srcs)
  add_executable(speleo-sim ${sim_cli_srcs})
  target_link_libraries(speleo-sim PRIVATE speleo::sim speleo::io CLI11::CLI11 speleo_warnings)
endif()

# speleo-occupancy-bench: insert_points vs octomap::OcTree::insertPointCloud on the same rays.
find_package(octomap REQUIRED)
add_executable(speleo-occupancy-bench occupancy_bench/main.cpp)
target_link_libraries(speleo-occupancy-bench PRIVATE speleo::occupancy speleo::gmm speleo::sensors
                                                     ${OCTOMAP_LIBRARIES} nlohmann_json::nlohmann_json CLI11::CLI11
                                                     speleo_warnings)
target_include_directories(speleo-occupancy-bench SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})

# speleo-plan-bench: one MCTS + CSQMI planning cycle on a procedural-cave local grid beside its baselines.
add_executable(speleo-plan-bench plan_bench/main.cpp)
target_link_libraries(speleo-plan-bench PRIVATE speleo::planning speleo::sim speleo::io nlohmann_json::nlohmann_json
                                                CLI11::CLI11 speleo_warnings)
