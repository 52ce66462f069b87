# Link pacing (issue 4): the pacing option read from robot and mission files, passed by the mission runner
# into each robot's config, and turned into the pacer and the flow-controller bound (no network).
add_executable(test_pacing pacing_options_test.cpp)
target_link_libraries(test_pacing PRIVATE speleo_test_support GTest::gtest_main speleo::robot_agent speleo::mission
                                          speleo_warnings)
speleo_discover_tests(test_pacing LABELS pacing TIMEOUT 60)
