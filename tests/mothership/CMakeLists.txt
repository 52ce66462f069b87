# Mothership tests (issue 5), label "mothership":
#  - test_mothership_unit: the DDS-free core (reduction, map, journal, codec, exports, options) against
#    closed forms, brute force and OctoMap's own reader;
#  - test_mothership_process: real speleo-mothership processes fed by speleo-mothership-test-publisher over
#    DDS (bad keyframes, SIGKILL and journal replay), each test in its own domain id (60-69);
#  - test_mothership_fault (labels mothership, fault): kill -9 mid-stream and restart, a full export disk.
find_package(octomap REQUIRED)
find_package(CLI11 REQUIRED)

file(GLOB unit_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp")
add_executable(test_mothership_unit ${unit_srcs})
target_include_directories(test_mothership_unit SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(test_mothership_unit PRIVATE speleo_test_support GTest::gtest_main speleo::mothership_core
                                                   ${OCTOMAP_LIBRARIES} speleo_warnings)
gtest_discover_tests(test_mothership_unit DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "mothership" TIMEOUT 120)

# (speleo-mothership is defined later, in mothership/: target names resolve at generate time.)
  file(GLOB publisher_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/publisher/*.cpp")
  add_executable(speleo-mothership-test-publisher ${publisher_srcs})
  target_link_libraries(speleo-mothership-test-publisher PRIVATE speleo::idl speleo::qos CLI11::CLI11
                                                                 speleo_warnings)

  file(GLOB process_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/process/*.cpp"
       "${CMAKE_SOURCE_DIR}/tests/integration/child_process.cpp")
  add_executable(test_mothership_process ${process_srcs})
  target_include_directories(test_mothership_process PRIVATE "${CMAKE_SOURCE_DIR}/tests/integration")
  target_link_libraries(test_mothership_process PRIVATE speleo_test_support GTest::gtest_main
                                                        speleo::mothership_core nlohmann_json::nlohmann_json
                                                        speleo_warnings)
  add_dependencies(test_mothership_process speleo-mothership speleo-mothership-test-publisher)
  gtest_discover_tests(test_mothership_process DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "mothership" TIMEOUT 120)

  # Faults of issue 9 with real processes (kill -9 mid-stream and restart, export onto a full tmpfs): labels
  # "fault" and "mothership", domains 100-101.
  file(GLOB fault_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/fault/*.cpp"
       "${CMAKE_SOURCE_DIR}/tests/integration/child_process.cpp")
  add_executable(test_mothership_fault ${fault_srcs})
  target_include_directories(test_mothership_fault PRIVATE "${CMAKE_SOURCE_DIR}/tests/integration")
  target_link_libraries(test_mothership_fault PRIVATE speleo_test_support GTest::gtest_main
                                                      nlohmann_json::nlohmann_json speleo_warnings)
  add_dependencies(test_mothership_fault speleo-mothership speleo-mothership-test-publisher)
  # One add_test per test (the names in fault/mothership_fault_test.cpp): gtest_discover_tests flattens
  # PROPERTIES, so LABELS "a;b" would set only the first label and lose the properties after it.
  foreach(t KillNineMidStreamReplaysTheSameMapAndCatchesUpWithoutDuplicates
            ExportOntoAFullDiskFailsClearlyAndLeavesThePreviousExportIntact)
    add_test(NAME MothershipFaultTest.${t} COMMAND test_mothership_fault --gtest_filter=MothershipFaultTest.${t})
    set_tests_properties(MothershipFaultTest.${t} PROPERTIES LABELS "mothership;fault" TIMEOUT 180
                         SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
  endforeach()

# The dashboard's static server and browser tests.
add_subdirectory(dashboard)
