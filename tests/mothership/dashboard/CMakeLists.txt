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

# End to end (label "browser"): a short real mission (speleo-mission: mothership + 2 robots, DDS domain 70)
# exports into a scratch folder; speleo-mothership --serve serves it with the built page; headless Chromium
# (playwright-core, Debian's /usr/bin/chromium) checks it against the export's own files. Skips (77) with
# the reason when node, Chromium or the built page is missing. Screenshot: BUILD/tests/artifacts/dashboard.png.
add_test(NAME dashboard_browser
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/browser_test.sh" "${CMAKE_BINARY_DIR}" "${CMAKE_SOURCE_DIR}")
set_tests_properties(dashboard_browser PROPERTIES LABELS "browser;dashboard" TIMEOUT 300 SKIP_RETURN_CODE 77
                                                  RUN_SERIAL TRUE)
