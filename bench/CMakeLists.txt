# Benchmarks (Google Benchmark). Not part of pass/fail; figures go to docs/performance.md.
find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "bench: Google Benchmark not found; benchmarks skipped")
  return()
endif()

# orocos KDL, the anchor for FK + Jacobian. Debian's liborocos-kdl-dev 1.5 installs
# orocos_kdl-config.cmake without an exported target: orocos_kdl_LIBRARIES is the bare name
# "orocos-kdl" (a -l flag that only works from the default linker path) and orocos_kdl_INCLUDE_DIRS
# holds Eigen, not KDL. Use the exported target when a newer KDL provides one; otherwise wrap the
# library and its headers in a local imported target (imported include dirs are SYSTEM, so KDL's
# headers do not trip our warnings).
find_package(orocos_kdl QUIET)
set(dualarm_kdl_target "")
if(orocos_kdl_FOUND)
  if(TARGET orocos-kdl)
    set(dualarm_kdl_target orocos-kdl)
  else()
    find_library(DUALARM_KDL_LIBRARY NAMES orocos-kdl)
    find_path(DUALARM_KDL_INCLUDE_DIR kdl/chain.hpp)
    if(DUALARM_KDL_LIBRARY AND DUALARM_KDL_INCLUDE_DIR)
      add_library(dualarm_bench_kdl UNKNOWN IMPORTED)
      set_target_properties(dualarm_bench_kdl PROPERTIES
        IMPORTED_LOCATION "${DUALARM_KDL_LIBRARY}"
        INTERFACE_INCLUDE_DIRECTORIES "${DUALARM_KDL_INCLUDE_DIR}")
      target_link_libraries(dualarm_bench_kdl INTERFACE Eigen3::Eigen)
      set(dualarm_kdl_target dualarm_bench_kdl)
    endif()
  endif()
endif()
if(dualarm_kdl_target)
  message(STATUS "bench: orocos KDL ${orocos_kdl_VERSION} found; KDL anchor benchmarks enabled")
else()
  message(STATUS "bench: orocos KDL not found; KDL anchor benchmarks skipped")
endif()

file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM bench_sources ${CMAKE_CURRENT_SOURCE_DIR}/bench_vision.cpp)  # its own binary, below
if(bench_sources)
  add_executable(dualarm_bench ${bench_sources})
  target_link_libraries(dualarm_bench PRIVATE dualarm::control benchmark::benchmark dualarm_warnings)
  if(dualarm_kdl_target)
    target_link_libraries(dualarm_bench PRIVATE ${dualarm_kdl_target})
    target_compile_definitions(dualarm_bench PRIVATE DUALARM_HAVE_KDL=1)
  endif()
endif()

# The vision pipeline against the bare libapriltag call (its own main and libraries).
add_executable(dualarm_bench_vision bench_vision.cpp)
target_link_libraries(dualarm_bench_vision PRIVATE dualarm::vision dualarm::hostsim benchmark::benchmark dualarm_warnings)
