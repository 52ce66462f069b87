# Integration suite (label "integration"): real separate processes over DDS (UDP loopback and shared
# memory), each test in its own domain id. speleo-dds-probe is the process the tests start.
find_package(CLI11 REQUIRED)
file(GLOB probe_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/probe/*.cpp")
# The bench subcommands start the probe's own publisher and receiver as child processes.
add_executable(speleo-dds-probe ${probe_srcs} "${CMAKE_CURRENT_SOURCE_DIR}/child_process.cpp")
target_link_libraries(speleo-dds-probe PRIVATE speleo::robot_agent speleo::sensors nlohmann_json::nlohmann_json
                                               CLI11::CLI11 speleo_warnings)

file(GLOB integration_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_executable(test_integration ${integration_srcs})
target_link_libraries(test_integration PRIVATE speleo_test_support GTest::gtest_main speleo::robot_agent
                                               nlohmann_json::nlohmann_json speleo_warnings)
add_dependencies(test_integration speleo-dds-probe)
gtest_discover_tests(test_integration DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "integration" TIMEOUT 60)

# Mission tests (mission_test.cpp): speleo-mission starts real speleo-robot processes; the checker reads their
# grids against the simulator's ground truth (speleo::sim, through speleo::robot_agent).
# (Defined later in the top-level CMakeLists; add_dependencies resolves names at generate time.)
add_dependencies(test_integration speleo-mission speleo-robot)

# Exploring team (explore/): a real two-robot exploring mission (issue 8), longer than the 60 s the suite
# above allows each test; domains 115-116.
add_executable(test_explore_mission "${CMAKE_CURRENT_SOURCE_DIR}/explore/explore_mission_test.cpp")
target_link_libraries(test_explore_mission PRIVATE speleo_test_support GTest::gtest_main speleo::sim
                                                   nlohmann_json::nlohmann_json speleo_warnings)
add_dependencies(test_explore_mission speleo-mission speleo-robot)
gtest_discover_tests(test_explore_mission DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "integration" TIMEOUT 150)

# speleo-bench explore --mode dds (explore/explore_dds_test.cpp, label explore): one trial of real exploring
# robots and a mothership, scored by the bench and checked against a recount here; domain 181.
add_executable(test_explore_dds "${CMAKE_CURRENT_SOURCE_DIR}/explore/explore_dds_test.cpp")
target_link_libraries(test_explore_dds PRIVATE speleo_test_support GTest::gtest_main speleo::sim
                                               nlohmann_json::nlohmann_json speleo_warnings)
add_dependencies(test_explore_dds speleo-bench speleo-robot speleo-mothership)
speleo_discover_tests(test_explore_dds LABELS integration explore TIMEOUT 180)

# kill -9 a robot and restart it (restart/, issue 9, labels fault and integration): a real speleo-robot killed
# twice and restarted on its folder, a real speleo-mothership; domain 161.
add_executable(test_robot_restart "${CMAKE_CURRENT_SOURCE_DIR}/restart/robot_restart_test.cpp")
target_link_libraries(test_robot_restart PRIVATE speleo_test_support GTest::gtest_main speleo::robot_agent
                                                 speleo::mothership_core nlohmann_json::nlohmann_json speleo_warnings)
target_sources(test_robot_restart PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/child_process.cpp"
                                          "${CMAKE_CURRENT_SOURCE_DIR}/restart/outbox_journal_oracle.cpp")
target_include_directories(test_robot_restart PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
add_dependencies(test_robot_restart speleo-robot speleo-mothership)
speleo_discover_tests(test_robot_restart LABELS integration fault TIMEOUT 240)

# speleo-mission run restarts a dead robot (restart/mission_restart_test.cpp, issue 9, labels fault and
# integration): the launcher's robot killed with SIGKILL, its restart checked with the same oracle; domains
# 206-207.
add_executable(test_mission_restart "${CMAKE_CURRENT_SOURCE_DIR}/restart/mission_restart_test.cpp"
                                    "${CMAKE_CURRENT_SOURCE_DIR}/restart/outbox_journal_oracle.cpp"
                                    "${CMAKE_CURRENT_SOURCE_DIR}/child_process.cpp")
target_link_libraries(test_mission_restart PRIVATE speleo_test_support GTest::gtest_main speleo::robot_agent
                                                   speleo::mothership_core speleo::mission nlohmann_json::nlohmann_json
                                                   speleo_warnings)
target_include_directories(test_mission_restart PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
add_dependencies(test_mission_restart speleo-mission speleo-robot speleo-mothership)
speleo_discover_tests(test_mission_restart LABELS integration fault TIMEOUT 240)
