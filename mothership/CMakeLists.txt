# mothership/: speleo-mothership (issue 5). Filled in by the mothership work.

# Static HTTP server for the dashboard (speleo-mothership --serve): its own small library, no DDS, so its
# unit test builds alone.
add_library(speleo_static_server STATIC src/static_server.cpp)
target_include_directories(speleo_static_server PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(speleo_static_server PRIVATE nlohmann_json::nlohmann_json speleo_warnings)
add_library(speleo::static_server ALIAS speleo_static_server)
# The dashboard page (npm + esbuild into BUILD/mothership/dashboard/dist, when node and npm exist).
add_subdirectory(dashboard)
