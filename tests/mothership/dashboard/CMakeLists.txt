# Dashboard tests (issue 5, item 4): the static server over a real loopback socket (unit), and the page in
# headless Chromium against a real export made by the real mothership (label "browser").
add_executable(test_mothership_static_server static_server_test.cpp)
target_link_libraries(test_mothership_static_server PRIVATE speleo::static_server speleo_test_support
                                                            GTest::gtest_main nlohmann_json::nlohmann_json
                                                            speleo_warnings)
gtest_discover_tests(test_mothership_static_server DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS "mothership;dashboard" TIMEOUT 60)

# The page's parsers (PLY, CSV) under node's own test runner, against files the tests write byte by byte.
if(SPELEO_NODE)
  add_test(NAME dashboard_js_unit COMMAND "${SPELEO_NODE}" --test ply.test.mjs csv.test.mjs
           WORKING_DIRECTORY "${CMAKE_SOURCE_DIR}/mothership/dashboard/test/unit")
  set_tests_properties(dashboard_js_unit PROPERTIES LABELS "dashboard" TIMEOUT 60)
endif()

