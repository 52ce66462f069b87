# Fuzz targets (issue 9, label "fuzz"): one per decoder of outside data, each a fuzz_<name>.cpp with
# LLVMFuzzerTestOneInput and a seed corpus in corpus/<name>/ (small files made by this project).
#  - SPELEO_FUZZ=ON (clang): fuzz_<name> are libFuzzer programs, everything built with
#    -fsanitize=fuzzer-no-link,address,undefined; tools/fuzz/run-fuzzers.sh configures that build and runs them.
#  - otherwise (GCC, the default): fuzz_<name>_replay link replay_main.cpp, and ctest replays every corpus
#    file plus 200 deterministic mutations of each (fuzz_replay_<name>).
# Either way every corpus file named regression-* (an input that once broke a target) is its own test,
# fuzz_regression_<name>_<file>.
set(speleo_fuzz_corpus "${CMAKE_CURRENT_SOURCE_DIR}/corpus")
if(SPELEO_FUZZ)
  add_custom_target(speleo_fuzzers)
endif()

function(speleo_fuzz_target name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  set(src "${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${name}.cpp")
  if(SPELEO_FUZZ)
    set(exe fuzz_${name})
    add_executable(${exe} ${src})
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
    add_dependencies(speleo_fuzzers ${exe})
  else()
    set(exe fuzz_${name}_replay)
    add_executable(${exe} ${src} "${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp")
    add_test(NAME fuzz_replay_${name} COMMAND ${exe} --mutations 200 "${speleo_fuzz_corpus}/${name}")
    set_tests_properties(fuzz_replay_${name} PROPERTIES LABELS "fuzz" TIMEOUT 300)
  endif()
  target_include_directories(${exe} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_link_libraries(${exe} PRIVATE ${F_LIBS} speleo_warnings)
  file(GLOB regressions CONFIGURE_DEPENDS "${speleo_fuzz_corpus}/${name}/regression-*")
  foreach(r ${regressions})
    get_filename_component(rn "${r}" NAME)
    if(SPELEO_FUZZ)
      add_test(NAME fuzz_regression_${name}_${rn} COMMAND ${exe} "${r}")
    else()
      add_test(NAME fuzz_regression_${name}_${rn} COMMAND ${exe} --mutations 0 "${r}")
    endif()
    set_tests_properties(fuzz_regression_${name}_${rn} PROPERTIES LABELS "fuzz" TIMEOUT 60)
  endforeach()
endfunction()

speleo_fuzz_target(compact_codec LIBS speleo::gmm)
speleo_fuzz_target(paper_codec LIBS speleo::gmm)
speleo_fuzz_target(png_depth LIBS speleo::io)
speleo_fuzz_target(map_json LIBS speleo::io)
speleo_fuzz_target(cloud_pcd LIBS speleo::io_pcl)
speleo_fuzz_target(cloud_ply LIBS speleo::io_pcl)
speleo_fuzz_target(procedural_spec LIBS speleo::sim)
speleo_fuzz_target(sdf_world LIBS speleo::sim)
speleo_fuzz_target(mission_options LIBS speleo::mission)
speleo_fuzz_target(journal LIBS speleo::mothership_core)
speleo_fuzz_target(outbox LIBS speleo::robot_agent)

# The binary seeds' generator (see make_corpus.cpp); not a test.
if(NOT SPELEO_FUZZ)
  add_executable(fuzz_make_corpus "${CMAKE_CURRENT_SOURCE_DIR}/make_corpus.cpp")
  target_link_libraries(fuzz_make_corpus PRIVATE speleo::gmm speleo::io speleo::mothership_core
                                                 speleo::robot_agent speleo_warnings)
endif()
