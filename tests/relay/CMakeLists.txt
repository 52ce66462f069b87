# Relay tests (issue 6, label "relay"): link model, scheduler against an offline EDF oracle, accounting,
# bad config, and (relay_dds_test.cpp) the real-time DDS mode in real processes against the discrete-event
# mode.
file(GLOB relay_unit_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp")
add_executable(test_relay ${relay_unit_srcs})
target_link_libraries(test_relay PRIVATE speleo_test_support GTest::gtest_main speleo::relay_core
                                         speleo::mothership_core speleo_warnings)
gtest_discover_tests(test_relay DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "relay" TIMEOUT 60)

# (relay/ is added after tests/: names resolve at generate time, so no if(TARGET ...) here.)
if(TRUE)
  file(GLOB relay_dds_test_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/dds/*.cpp")
  add_executable(test_relay_dds ${relay_dds_test_srcs} "${CMAKE_CURRENT_SOURCE_DIR}/../integration/child_process.cpp")
  target_include_directories(test_relay_dds PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/../integration")
  target_link_libraries(test_relay_dds PRIVATE speleo_test_support GTest::gtest_main speleo::relay_core
                                               nlohmann_json::nlohmann_json speleo_warnings)
  add_dependencies(test_relay_dds speleo-relay)
  speleo_discover_tests(test_relay_dds LABELS relay integration TIMEOUT 120 LOCK relay_dds)
endif()

# Relay DDS tests share the lock relay_dds: run side by side under ctest -j2 in a fresh clone, the Earth
# station of one received nothing (each passed alone).
# The whole chain (relay_mission_test.cpp): speleo-mission runs the relay mission's robots, mothership, relay
# and Earth station; the checker replays the mothership's journal (mothership_core) against Earth's map.
add_executable(test_relay_mission "${CMAKE_CURRENT_SOURCE_DIR}/mission/relay_mission_test.cpp")
target_link_libraries(test_relay_mission PRIVATE speleo_test_support GTest::gtest_main speleo::mothership_core
                                                 speleo::io nlohmann_json::nlohmann_json speleo_warnings)
add_dependencies(test_relay_mission speleo-mission speleo-robot speleo-mothership speleo-relay)
speleo_discover_tests(test_relay_mission LABELS relay integration TIMEOUT 180 LOCK relay_dds)
