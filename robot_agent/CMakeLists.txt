# robot_agent/: the robot's DDS side (keyframe conversion and validation, keyframe publisher and subscriber)
# and the robot agent application (speleo-robot). Uses common/, idl/ and qos/ only; talks to other services
# through DDS topics.
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
file(GLOB robot_agent_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
add_library(speleo_robot_agent STATIC ${robot_agent_srcs})
target_include_directories(speleo_robot_agent PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(speleo_robot_agent
  PUBLIC speleo::idl speleo::qos speleo::gmm speleo::sensors speleo::occupancy speleo::sim speleo::io
         speleo::planning speleo::explore
  PRIVATE yaml-cpp nlohmann_json::nlohmann_json speleo_warnings)
add_library(speleo::robot_agent ALIAS speleo_robot_agent)

# speleo-robot: thin main over RobotApp.
add_executable(speleo-robot app/main.cpp)
target_link_libraries(speleo-robot PRIVATE speleo::robot_agent CLI11::CLI11 speleo_warnings)
