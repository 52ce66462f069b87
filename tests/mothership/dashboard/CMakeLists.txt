# Dashboard tests (issue 5, item 4): the static server over a real loopback socket (unit), and the page in
# headless Chromium against a real export made by the real mothership (label "browser").
add_executable(test_mothership_static_server static_server_test.cpp)
target_link_libraries(test_mothership_static_server PRIVATE speleo::static_server speleo_test_support
                                                            GTest::gtest_main nlohmann_json::nlohmann_json
                                                            speleo_warnings)
gtest_discover_tests(test_mothership_static_server DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS "mothership;dashboard" TIMEOUT 60)
