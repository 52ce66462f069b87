# common/: the pure core. No DDS, no service code. One static library per module; each module's
# sources are every .cpp under src/<module>/ (headers in include/speleo/<module>/).
function(speleo_module name)
  cmake_parse_arguments(M "" "" "DEPS" ${ARGN})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/${name}/*.cpp")
  if(NOT srcs)  # a module being started: headers only so far
    add_library(speleo_${name} INTERFACE)
    target_include_directories(speleo_${name} INTERFACE "${CMAKE_CURRENT_SOURCE_DIR}/include")
    target_link_libraries(speleo_${name} INTERFACE ${M_DEPS})
  else()
    add_library(speleo_${name} STATIC ${srcs})
    target_include_directories(speleo_${name} PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
    target_link_libraries(speleo_${name} PUBLIC ${M_DEPS} PRIVATE speleo_warnings)
    set_target_properties(speleo_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  endif()
  add_library(speleo::${name} ALIAS speleo_${name})
endfunction()

speleo_module(geometry DEPS Eigen3::Eigen)
speleo_module(sensors DEPS speleo::geometry)
speleo_module(gmm DEPS speleo::geometry)
speleo_module(io DEPS speleo::gmm speleo::sensors nlohmann_json::nlohmann_json PNG::PNG)

# PCL stays behind this one small reader module: linking pcl_io drags in VTK and Qt.
find_package(PCL 1.13 REQUIRED COMPONENTS common io)
speleo_module(io_pcl DEPS speleo::io)
if(TARGET speleo_io_pcl)
  get_target_property(io_pcl_type speleo_io_pcl TYPE)
  if(io_pcl_type STREQUAL "STATIC_LIBRARY")
    target_include_directories(speleo_io_pcl SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
    target_link_libraries(speleo_io_pcl PRIVATE ${PCL_LIBRARIES})
  endif()
endif()

# Simulation: worlds (Assimp meshes, Gazebo SDF), the procedural cave, the Embree depth camera.
find_package(assimp REQUIRED)
find_package(embree 3 REQUIRED)
find_package(tinyxml2 REQUIRED)
find_package(yaml-cpp REQUIRED)
speleo_module(sim DEPS speleo::sensors speleo::io)
if(TARGET speleo_sim)
  get_target_property(sim_type speleo_sim TYPE)
  if(sim_type STREQUAL "STATIC_LIBRARY")
    target_link_libraries(speleo_sim PRIVATE assimp::assimp embree tinyxml2::tinyxml2 yaml-cpp)
  endif()
endif()

# The EM inner loops are written for the vectoriser: allow `#pragma omp simd` (no OpenMP runtime).
if(TARGET speleo_gmm)
  # -fno-trapping-math: no FP-exception traps are used, and without it GCC will not if-convert the
  # selects in the E-step loops (results stay IEEE: this is not -ffast-math).
  target_compile_options(speleo_gmm PRIVATE -fopenmp-simd -fno-trapping-math)
endif()

# Occupancy: the robot's local log-odds grid rebuilt from GMMs (and the OG baseline's grid). OctoMap is not
# one of its dependencies; only its comparison test and benchmark link liboctomap.
speleo_module(occupancy DEPS speleo::gmm speleo::sensors)

# Baselines of the paper's evaluation (§3.1): the occupancy-grid change-set codec, the OctoMap model and its
# .ot stream, fidelity scores, the fused map's occupied-voxel files (speleo::io). liboctomap is linked
# privately; its headers stay out of the public ones.
find_package(octomap REQUIRED)
speleo_module(baselines DEPS speleo::occupancy speleo::gmm speleo::io)
if(TARGET speleo_baselines)
  get_target_property(baselines_type speleo_baselines TYPE)
  if(baselines_type STREQUAL "STATIC_LIBRARY")
    target_include_directories(speleo_baselines SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
    target_link_libraries(speleo_baselines PRIVATE ${OCTOMAP_LIBRARIES} PNG::PNG)
  endif()
endif()

# Planning (§2.2): motion primitives, collision checks, CSQMI information reward, MCTS, inter-robot checks.
speleo_module(planning DEPS speleo::occupancy speleo::sensors speleo::geometry)

# Exploration harness (issue 8, item 5): the DDS-free N-robot team with link models, coverage, statistics.
speleo_module(explore DEPS speleo::planning speleo::sim speleo::gmm speleo::baselines speleo::occupancy)
# explore's coverage_log: reader (coverage_log_yaml.cpp) uses speleo::io's YAML fields.
if(TARGET speleo_explore)
  target_link_libraries(speleo_explore PRIVATE yaml-cpp)
endif()
