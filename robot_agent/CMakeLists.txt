# robot_agent/: the robot's DDS side (keyframe conversion and validation, keyframe publisher and subscriber).
# Uses common/, idl/ and qos/ only; talks to other services through DDS topics.
file(GLOB robot_agent_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
add_library(speleo_robot_agent STATIC ${robot_agent_srcs})
target_include_directories(speleo_robot_agent PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(speleo_robot_agent PUBLIC speleo::idl speleo::qos speleo::gmm PRIVATE speleo_warnings)
add_library(speleo::robot_agent ALIAS speleo_robot_agent)
