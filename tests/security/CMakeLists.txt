# DDS Security tests (issue 9, label "security"): real separate speleo-security-probe processes over UDP
# loopback with Fast DDS's built-in plugins and a PKI made by deploy/security/make-mission-pki.sh; domains
# 130-136 (secured_mission_test.cpp: 170-172, 174).
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)
add_executable(speleo-security-probe "${CMAKE_CURRENT_SOURCE_DIR}/probe/main.cpp")
target_link_libraries(speleo-security-probe PRIVATE speleo::idl speleo::qos nlohmann_json::nlohmann_json
                                                    CLI11::CLI11 speleo_warnings)

add_executable(test_security "${CMAKE_CURRENT_SOURCE_DIR}/security_test.cpp"
                             "${CMAKE_SOURCE_DIR}/tests/integration/child_process.cpp")
target_include_directories(test_security PRIVATE "${CMAKE_SOURCE_DIR}/tests/integration")
target_link_libraries(test_security PRIVATE speleo_test_support GTest::gtest_main speleo::qos speleo::io
                                            yaml-cpp nlohmann_json::nlohmann_json speleo_warnings)
add_dependencies(test_security speleo-security-probe)
gtest_discover_tests(test_security DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "security" TIMEOUT 90)

# The secured mission (issue 9 item 2): speleo-mission run with dds.security on, real robot, mothership,
# relay and Earth station processes beside plain and forging probes; bad security settings refused
# (domains 170-172).
add_executable(test_secured_mission "${CMAKE_CURRENT_SOURCE_DIR}/secured_mission_test.cpp"
                                    "${CMAKE_SOURCE_DIR}/tests/integration/child_process.cpp")
target_include_directories(test_secured_mission PRIVATE "${CMAKE_SOURCE_DIR}/tests/integration")
target_link_libraries(test_secured_mission PRIVATE speleo_test_support GTest::gtest_main
                                                   nlohmann_json::nlohmann_json speleo_warnings)
add_dependencies(test_secured_mission speleo-security-probe speleo-mission speleo-robot speleo-mothership
                 speleo-relay)
speleo_discover_tests(test_secured_mission LABELS security integration TIMEOUT 180)
