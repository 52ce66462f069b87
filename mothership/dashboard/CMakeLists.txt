# mothership/dashboard/: the map-fusion dashboard, a static page built offline from npm packages (three.js,
# esbuild) into BUILD/mothership/dashboard/dist. `npm ci` installs into the build tree (node_modules never
# lands in the source tree); the page's sources are bundled from here. Needs node and npm; without them the
# target is not defined and the dashboard tests skip.
option(SPELEO_DASHBOARD "Build the dashboard page (needs node and npm)" ON)
find_program(SPELEO_NODE node)
find_program(SPELEO_NPM npm)
set(SPELEO_DASHBOARD_DIST "${CMAKE_CURRENT_BINARY_DIR}/dist" CACHE INTERNAL "Built dashboard page")
set(SPELEO_DASHBOARD_MODULES "${CMAKE_CURRENT_BINARY_DIR}/node_modules" CACHE INTERNAL "Dashboard node_modules")
if(NOT SPELEO_DASHBOARD)
  message(STATUS "speleo_dashboard: off (SPELEO_DASHBOARD=OFF)")
  return()
endif()
if(NOT SPELEO_NODE OR NOT SPELEO_NPM)
  message(STATUS "speleo_dashboard: node or npm not found, the dashboard page is not built "
                 "(deploy/install-deps.sh installs them)")
  return()
endif()

set(work "${CMAKE_CURRENT_BINARY_DIR}")
set(src "${CMAKE_CURRENT_SOURCE_DIR}")

# npm ci into the build tree, again whenever package.json or the lock file changes.
add_custom_command(
  OUTPUT "${work}/npm-ci.stamp"
  COMMAND "${CMAKE_COMMAND}" -E copy_if_different "${src}/package.json" "${src}/package-lock.json" "${work}"
  COMMAND "${SPELEO_NPM}" ci --no-audit --no-fund --loglevel=error
  COMMAND "${CMAKE_COMMAND}" -E touch "${work}/npm-ci.stamp"
  DEPENDS "${src}/package.json" "${src}/package-lock.json"
  WORKING_DIRECTORY "${work}"
  COMMENT "dashboard: npm ci (three.js, esbuild, playwright-core) into ${work}"
  VERBATIM)

file(GLOB_RECURSE dashboard_sources CONFIGURE_DEPENDS "${src}/src/*.js" "${src}/src/*.css")
add_custom_command(
  OUTPUT "${work}/dist/index.html" "${work}/dist/dashboard.js"
  COMMAND "${SPELEO_NODE}" "${src}/build.mjs" --modules "${work}/node_modules" --outdir "${work}/dist"
  DEPENDS "${work}/npm-ci.stamp" "${src}/build.mjs" "${src}/index.html" ${dashboard_sources}
  WORKING_DIRECTORY "${src}"
  COMMENT "dashboard: bundling the page into ${work}/dist"
  VERBATIM)
add_custom_target(speleo_dashboard ALL DEPENDS "${work}/dist/index.html")
