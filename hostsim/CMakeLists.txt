# dualarm::hostsim — the simulated robot, the objects' contact physics (their data sheets, the tag
# layouts and the YAML field reader are dualarm::config's), sensors, cameras, operator, and the
# wire-level servers. The servers speak the drivers' protocols with the drivers' own codecs
# (dualarm::drivers); drivers never depend on hostsim.
file(GLOB DUALARM_HOSTSIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(dualarm_hostsim ${DUALARM_HOSTSIM_SOURCES})
add_library(dualarm::hostsim ALIAS dualarm_hostsim)
target_include_directories(dualarm_hostsim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dualarm_hostsim PUBLIC dualarm::config dualarm::control dualarm::drivers PRIVATE yaml-cpp dualarm_warnings)
target_link_libraries(dualarm_hostsim PRIVATE PkgConfig::APRILTAG)  # tag bitmaps for the simulated cameras
if(DUALARM_SANITIZE)
  # The renderer is the sanitizer suite's hottest code (the locate and whole-scenario tests): at
  # -O2 instead of the preset's -O1 it takes half the time, still fully instrumented.
  set_source_files_properties(src/simulated_camera.cpp PROPERTIES COMPILE_OPTIONS -O2)
endif()
