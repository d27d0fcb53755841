# dualarm::sim — the scenario harnesses of `dualarm sim`: each builds the firmware's cycles against
# hostsim's devices (the simulated world, cameras, operator, the wire servers) and runs them with
# the firmware's runners, in lockstep or on the wall clock. sim -> firmware, hostsim; never back.
file(GLOB DUALARM_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(dualarm_sim ${DUALARM_SIM_SOURCES})
add_library(dualarm::sim ALIAS dualarm_sim)
target_include_directories(dualarm_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dualarm_sim PUBLIC dualarm::firmware dualarm::hostsim PRIVATE dualarm_warnings)
# The built-in operator script of `dualarm sim` (the whole scenario), from config/operators/.
file(READ ${PROJECT_SOURCE_DIR}/config/operators/mission.yaml DUALARM_MISSION_OPERATOR_YAML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/config/operators/mission.yaml)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/builtin_operator.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/dualarm/sim/builtin_operator.hpp @ONLY)
target_include_directories(dualarm_sim PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
