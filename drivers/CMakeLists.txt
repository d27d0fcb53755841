# dualarm::drivers — the robot link and the F/T sensors: wire formats (pure codecs and sequence
# trackers on caller-provided buffers), transports (UDP, SocketCAN, an in-process CAN pair) and the
# drivers behind control's RobotLink / FtSource seams. Per-cycle calls are non-blocking, bounded and
# allocation-free; start-up may throw. Depends on dualarm::control only (the seams it implements).
file(GLOB DUALARM_DRIVERS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(dualarm_drivers ${DUALARM_DRIVERS_SOURCES})
add_library(dualarm::drivers ALIAS dualarm_drivers)
target_include_directories(dualarm_drivers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dualarm_drivers PUBLIC dualarm::control PRIVATE dualarm_warnings)
target_compile_features(dualarm_drivers PUBLIC cxx_std_20)
