cmake_minimum_required(VERSION 3.25)
project(dualarm VERSION 0.1.0 LANGUAGES CXX)

# dualarm: a hard-real-time controller for human-directed dual-arm manipulation.
# One library per top-level folder; dependencies point down only:
#   tools -> sim -> firmware -> drivers, vision, config -> control -> Eigen
#           sim -> hostsim -> drivers, config -> control
#   (firmware, the program on the robot host, never reaches hostsim; docs/architecture.md)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(DUALARM_BUILD_TESTS "Build the tests" ON)
option(DUALARM_BUILD_BENCH "Build the benchmarks" ON)
option(DUALARM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DUALARM_WERROR "Treat warnings as errors on project code" ON)
option(DUALARM_CCACHE "Compile through ccache when it is installed" ON)

# ccache as the compiler launcher (before any target: targets copy the launcher when created),
# unless the user set CMAKE_CXX_COMPILER_LAUNCHER (cache or environment). The cache is ccache's
# own, outside the clone (default ~/.cache/ccache, or CCACHE_DIR). CCACHE_BASEDIR makes the
# paths under this source tree relative in the hash and CCACHE_NOHASHDIR leaves the working
# directory out of it, so a later clone at another path on the same machine reuses the objects
# (those of the libraries and tools; the tests' unity sources name their files by absolute path and
# the tests get DUALARM_SOURCE_DIR, so their batches compile again in each clone).
if(DUALARM_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(DUALARM_CCACHE_PROGRAM ccache)
  if(DUALARM_CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${PROJECT_SOURCE_DIR}
        CCACHE_NOHASHDIR=true ${DUALARM_CCACHE_PROGRAM})
  endif()
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d imgcodecs videoio)
find_package(PkgConfig REQUIRED)
pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)

# Warnings (and sanitizers) for project code, through an interface target.
add_library(dualarm_warnings INTERFACE)
target_compile_options(dualarm_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Wunused -Woverloaded-virtual -Wconversion -Wno-sign-conversion -Wnull-dereference
  -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough
  # GCC 12 reports false maybe-uninitialized positives inside Eigen's fixed-size SIMD code.
  $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>
  $<$<BOOL:${DUALARM_WERROR}>:-Werror>)
if(DUALARM_SANITIZE)
  # AddressSanitizer on everything; UndefinedBehaviorSanitizer on the project's libraries (all the
  # code that runs on the robot and in the simulator) but not on the test executables' own
  # translation units (DUALARM_TEST_TARGET), where it checks mostly GoogleTest's and the tests'
  # code and doubles the compile time (a unity batch of tests: 31 s with ASan, 59 s with both).
  target_compile_options(dualarm_warnings INTERFACE -fsanitize=address -fno-omit-frame-pointer
    $<$<NOT:$<BOOL:$<TARGET_PROPERTY:DUALARM_TEST_TARGET>>>:-fsanitize=undefined -fno-sanitize-recover=undefined>)
  target_link_options(dualarm_warnings INTERFACE -fsanitize=address,undefined)
  target_compile_definitions(dualarm_warnings INTERFACE DUALARM_SANITIZE=1)
endif()

add_subdirectory(control)
add_subdirectory(config)
add_subdirectory(drivers)
add_subdirectory(hostsim)
add_subdirectory(vision)
add_subdirectory(firmware)
add_subdirectory(sim)
add_subdirectory(tools)

if(DUALARM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DUALARM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
