# Multi-host tests (issue 9): real processes in network namespaces (deploy/netns/speleo-netns.sh), shaped links,
# the discovery server; each skips with a message where namespaces cannot be made (no root / CAP_NET_ADMIN).
# test_multihost: the whole chain (label multihost); test_multihost_fault: link loss/delay and outage (labels
# fault and multihost). Domains 120-125 and 128, one network namespace prefix per test (spl120-...; the secured
# chain: domain 125, spl125; the outage within the lease: domain 128, spl128).
# (speleo-mission and the services are added after tests/: names resolve at generate time.)
set(multihost_support multihost_lab.cpp "${CMAKE_CURRENT_SOURCE_DIR}/../integration/child_process.cpp")
foreach(suite chain fault)
  set(exe test_multihost_${suite})
  add_executable(${exe} ${suite}_test.cpp ${multihost_support})
  target_include_directories(${exe} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}" "${CMAKE_CURRENT_SOURCE_DIR}/../integration")
  target_link_libraries(${exe} PRIVATE speleo_test_support GTest::gtest_main speleo_mothership_core speleo::gmm
                                       speleo::io nlohmann_json::nlohmann_json speleo_warnings)
  add_dependencies(${exe} speleo-mission speleo-link-forwarder)
endforeach()
# The options without a network (label multihost, runs anywhere); robot_agent reads the robot configs back.
add_executable(test_multihost_options network_options_test.cpp)
target_link_libraries(test_multihost_options PRIVATE speleo_test_support GTest::gtest_main speleo::qos speleo::mission
                                                     speleo::robot_agent
                                                     speleo_warnings)
gtest_discover_tests(test_multihost_options DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "multihost" TIMEOUT 60)
gtest_discover_tests(test_multihost_chain DISCOVERY_TIMEOUT 60 TEST_LIST test_multihost_chain_TESTS
                     PROPERTIES LABELS "multihost" TIMEOUT 300)
# The secured chain is a security test too (ctest -L security runs it).
set(secured_chain "MultiHost.TheSameChainSecuredThroughInitialPeers")
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/chain_security_label.cmake"
     "list(FIND test_multihost_chain_TESTS \"${secured_chain}\" at)\nif(NOT at EQUAL -1)\n"
     "  set_tests_properties(\"${secured_chain}\" PROPERTIES LABELS \"multihost;security\")\nendif()\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${CMAKE_CURRENT_BINARY_DIR}/chain_security_label.cmake")
speleo_discover_tests(test_multihost_fault LABELS fault multihost TIMEOUT 300)

# The systemd units (deploy/systemd) through systemd-analyze verify in a scratch root; skipped without systemd.
add_test(NAME systemd_units_verify COMMAND "${CMAKE_SOURCE_DIR}/deploy/systemd/verify-units.sh")
set_tests_properties(systemd_units_verify PROPERTIES LABELS "multihost" SKIP_RETURN_CODE 77 TIMEOUT 60)
