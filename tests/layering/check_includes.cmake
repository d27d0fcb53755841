# The layering test, includes (docs/architecture.md, "Folders and dependencies"). Run as
#   cmake -DSOURCE_DIR=<tree> -P check_includes.cmake
# Fails (FATAL_ERROR, naming every offending file and line) if a file of a folder includes a
# header of a folder it must not reach:
#   control/  only control/ (and Eigen)
#   config/   control/, config/
#   drivers/  control/, drivers/
#   vision/   control/, vision/, config/
#   hostsim/  control/, config/, drivers/, vision/, hostsim/
#   firmware/ everything below it, never hostsim/, sim/ or tools/
#   sim/      everything but tools/
cmake_minimum_required(VERSION 3.25)
if(NOT SOURCE_DIR)
  message(FATAL_ERROR "check_includes.cmake: -DSOURCE_DIR=<tree> is required")
endif()
set(allowed_control "control")
set(allowed_config "control;config")
set(allowed_drivers "control;drivers")
set(allowed_vision "control;vision;config")
set(allowed_hostsim "control;config;drivers;vision;hostsim")
set(allowed_firmware "control;config;drivers;vision;firmware")
set(allowed_sim "control;config;drivers;vision;hostsim;firmware;sim")
set(violations "")
set(checked 0)
foreach(folder control config drivers vision hostsim firmware sim)
  file(GLOB_RECURSE files LIST_DIRECTORIES false "${SOURCE_DIR}/${folder}/*.cpp" "${SOURCE_DIR}/${folder}/*.hpp"
       "${SOURCE_DIR}/${folder}/*.in")
  foreach(f IN LISTS files)
    math(EXPR checked "${checked} + 1")
    file(STRINGS "${f}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"]dualarm/")
    foreach(line IN LISTS lines)
      string(REGEX MATCH "dualarm/([a-z_]+)/" m "${line}")
      set(target "${CMAKE_MATCH_1}")
      if(NOT target IN_LIST allowed_${folder})
        file(RELATIVE_PATH rel "${SOURCE_DIR}" "${f}")
        string(STRIP "${line}" line)
        string(APPEND violations "\n  ${rel}: ${line}  (${folder}/ must not include ${target}/)")
      endif()
    endforeach()
  endforeach()
endforeach()
if(checked EQUAL 0)
  message(FATAL_ERROR "check_includes.cmake: no source files under ${SOURCE_DIR}")
endif()
if(violations)
  message(FATAL_ERROR "layering: includes that point the wrong way:${violations}")
endif()
message(STATUS "layering: ${checked} files, every include points one way")
