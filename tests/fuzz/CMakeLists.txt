# Fuzz targets (docs/fuzzing.md). One source per target, fuzz_<name>.cpp; its seeds are in
# corpus/<name>/, crashes kept as regression inputs in regressions/<name>/.
#  - DUALARM_FUZZ=ON (clang, the `fuzz` preset, scripts/fuzz.sh): one libFuzzer executable per
#    target, bin/fuzz_<name>.
#  - otherwise: dualarm_fuzz_replay_tests runs every seed and regression input through the same
#    target bodies as a normal test; dualarm_fuzz_make_corpus regenerates corpus/.
set(DUALARM_FUZZ_TARGETS hsc hsc_session rdt ati_can robot_config object_config target_config skeleton)
set(DUALARM_FUZZ_LIBS dualarm::drivers dualarm::config dualarm::hostsim)

if(DUALARM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "DUALARM_FUZZ needs clang (libFuzzer): use the `fuzz` preset or scripts/fuzz.sh")
  endif()
  # Coverage instrumentation, ASan and UBSan for every project library (they all link
  # dualarm_warnings privately); libFuzzer's main only for the fuzz executables.
  target_compile_options(dualarm_warnings INTERFACE -fsanitize=fuzzer-no-link,address,undefined
                         -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(dualarm_warnings INTERFACE -fsanitize=address,undefined)
  foreach(name IN LISTS DUALARM_FUZZ_TARGETS)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_compile_definitions(fuzz_${name} PRIVATE DUALARM_LIBFUZZER=1)
    target_link_libraries(fuzz_${name} PRIVATE ${DUALARM_FUZZ_LIBS} dualarm_warnings)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  endforeach()
  add_custom_target(dualarm_fuzzers)
  list(TRANSFORM DUALARM_FUZZ_TARGETS PREPEND fuzz_ OUTPUT_VARIABLE fuzzer_executables)
  add_dependencies(dualarm_fuzzers ${fuzzer_executables})
else()
  list(TRANSFORM DUALARM_FUZZ_TARGETS PREPEND fuzz_ OUTPUT_VARIABLE fuzz_sources)
  list(TRANSFORM fuzz_sources APPEND .cpp)
  add_executable(dualarm_fuzz_replay_tests replay_test.cpp ${fuzz_sources})
  target_link_libraries(dualarm_fuzz_replay_tests PRIVATE ${DUALARM_FUZZ_LIBS} GTest::gtest GTest::gtest_main
                        dualarm_warnings)
  target_compile_definitions(dualarm_fuzz_replay_tests PRIVATE DUALARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  dualarm_discover_tests(dualarm_fuzz_replay_tests fuzz)  # tests/CMakeLists.txt

  add_executable(dualarm_fuzz_make_corpus EXCLUDE_FROM_ALL make_corpus.cpp)
  target_link_libraries(dualarm_fuzz_make_corpus PRIVATE ${DUALARM_FUZZ_LIBS} dualarm_warnings)
endif()
