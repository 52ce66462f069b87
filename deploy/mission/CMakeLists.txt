# deploy/mission/: the one-machine launcher (speleo-mission). It reads the mission file, writes each robot's
# config and starts the service processes; it links no service (robot_agent talks to it through files:
# robot.yaml in, status.json / stats.json out).
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
file(GLOB mission_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
add_library(speleo_mission STATIC ${mission_srcs})
target_include_directories(speleo_mission PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(speleo_mission PUBLIC speleo::geometry speleo::io speleo::planning speleo::explore
                                     PRIVATE yaml-cpp nlohmann_json::nlohmann_json speleo_warnings)
add_library(speleo::mission ALIAS speleo_mission)

add_executable(speleo-mission main.cpp)
target_link_libraries(speleo-mission PRIVATE speleo::mission CLI11::CLI11 speleo_warnings)
# The robot executable is found by its build path unless --robot-bin says otherwise.
target_compile_definitions(speleo-mission PRIVATE SPELEO_ROBOT_EXECUTABLE="$<TARGET_FILE:speleo-robot>")
add_dependencies(speleo-mission speleo-robot)
# The relay and its Earth station (issue 6), started when the mission file has a relay: section.
target_compile_definitions(speleo-mission PRIVATE SPELEO_RELAY_EXECUTABLE="$<TARGET_FILE:speleo-relay>")
add_dependencies(speleo-mission speleo-relay)
# The mothership (issue 5), started first and stopped last when the mission's mothership is enabled.
target_compile_definitions(speleo-mission PRIVATE SPELEO_MOTHERSHIP_EXECUTABLE="$<TARGET_FILE:speleo-mothership>")
add_dependencies(speleo-mission speleo-mothership)
# deploy/security/make-mission-pki.sh: the PKI of a secured mission whose file names no dds.security.folder.
target_compile_definitions(speleo-mission
  PRIVATE SPELEO_MAKE_PKI_SCRIPT="${CMAKE_SOURCE_DIR}/deploy/security/make-mission-pki.sh")
