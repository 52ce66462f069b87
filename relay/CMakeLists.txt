# relay/: the surface -> orbiter -> Earth link model and its one scheduler (issue 6).
#   speleo_relay_core: DDS-free (config, framing, link timelines, EDF queues, the chain, discrete-event
#     runner, outputs) so it builds and unit-tests in seconds.
#   speleo_relay_dds: the real-time clock over DDS (hop writer/reader pairs under flow controllers, the
#     MapProduct input, the Earth station).
#   speleo-relay: run | des | earth | offer (app/main.cpp).
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)

file(GLOB relay_core_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
add_library(speleo_relay_core STATIC ${relay_core_srcs})
target_include_directories(speleo_relay_core PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(speleo_relay_core
  PUBLIC speleo::gmm speleo::io speleo::baselines nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp speleo_warnings)
add_library(speleo::relay_core ALIAS speleo_relay_core)

file(GLOB relay_dds_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/dds/*.cpp")
if(relay_dds_srcs)
  add_library(speleo_relay_dds STATIC ${relay_dds_srcs})
  target_include_directories(speleo_relay_dds PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
  target_link_libraries(speleo_relay_dds PUBLIC speleo::relay_core speleo::idl speleo::qos
                                         PRIVATE speleo_warnings)
  add_library(speleo::relay_dds ALIAS speleo_relay_dds)
  add_executable(speleo-relay app/main.cpp)
  target_link_libraries(speleo-relay PRIVATE speleo::relay_dds CLI11::CLI11 speleo_warnings)
endif()
