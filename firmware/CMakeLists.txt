# dualarm::firmware — the program that runs on the robot host: the cycles (free motion, grasp,
# locate, mission), the runners, telemetry, timing, real-time set-up, the run configuration and
# the robot start-up. It includes nothing from hostsim/ and links no hostsim target (the layering
# test, tests/layering, checks both).
file(GLOB DUALARM_FIRMWARE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(dualarm_firmware ${DUALARM_FIRMWARE_SOURCES})
add_library(dualarm::firmware ALIAS dualarm_firmware)
target_include_directories(dualarm_firmware PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dualarm_firmware
  PUBLIC dualarm::control dualarm::drivers dualarm::config dualarm::vision Threads::Threads
  PRIVATE nlohmann_json::nlohmann_json yaml-cpp dualarm_warnings)
