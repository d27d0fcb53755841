# dualarm::tools — the `dualarm` command line and the host tools (report, paper, doctor, probes,
# jitter, vision). The library holds everything but main(), so tests can drive it.
file(GLOB DUALARM_TOOLS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM DUALARM_TOOLS_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/main.cpp)
add_library(dualarm_tools ${DUALARM_TOOLS_SOURCES})
add_library(dualarm::tools ALIAS dualarm_tools)
target_include_directories(dualarm_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The command files all include CLI11, header-only, which costs ~9 s of compile per translation
# unit at -O3 (a precompiled header did not help: most of it is code generation, not parsing).
# They compile as two unity groups: 174 s of compile became 69 s (Release, ninja -j2). Helpers in
# their anonymous namespaces therefore need names of their own across a group.
option(DUALARM_UNITY_COMMANDS "Compile the command files (CLI11) as two unity groups" ON)
if(DUALARM_UNITY_COMMANDS)
  set_target_properties(dualarm_tools PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
  set_source_files_properties(src/cli.cpp src/cmd_doctor.cpp src/cmd_jitter.cpp src/cmd_kinematics.cpp src/cmd_paper.cpp
                              PROPERTIES UNITY_GROUP commands_a)
  set_source_files_properties(src/cmd_probe.cpp src/cmd_report.cpp src/cmd_run.cpp src/cmd_sim.cpp src/cmd_vision.cpp
                              PROPERTIES UNITY_GROUP commands_b)
endif()
target_link_libraries(dualarm_tools
  PUBLIC dualarm::sim dualarm::firmware dualarm::hostsim dualarm::config dualarm::vision dualarm::drivers Threads::Threads
  PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json yaml-cpp dualarm_warnings)

add_executable(dualarm src/main.cpp)
target_link_libraries(dualarm PRIVATE dualarm::tools CLI11::CLI11 dualarm_warnings)
install(TARGETS dualarm RUNTIME DESTINATION bin)
# The commented run configuration (docs/run.md), as the template of /etc/dualarm/dualarm.yaml.
include(GNUInstallDirs)
install(FILES ${PROJECT_SOURCE_DIR}/config/run/example.yaml
        DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/dualarm RENAME dualarm.yaml.example)

# The systemd service unit (config/systemd/dualarm.service.in, docs/realtime.md): starts
# `dualarm run --config /etc/dualarm/dualarm.yaml` with LimitRTPRIO, LimitMEMLOCK=infinity,
# CPUAffinity and Restart=no. Its own component, so `cmake --install BUILD --component systemd`
# installs it alone.
set(DUALARM_SYSTEMD_UNIT_DIR "lib/systemd/system" CACHE STRING
    "Where the systemd unit is installed, relative to the install prefix")
# The unit is configured at install time, so ExecStart names the prefix it is installed under
# (`cmake --install BUILD --prefix P` gives ExecStart=P/bin/dualarm; DESTDIR only stages).
install(CODE "
  set(DUALARM_INSTALL_BINDIR \"\${CMAKE_INSTALL_PREFIX}/bin\")
  set(DUALARM_SYSTEMD_UNIT_DIR \"${DUALARM_SYSTEMD_UNIT_DIR}\")
  configure_file(\"${PROJECT_SOURCE_DIR}/config/systemd/dualarm.service.in\"
                 \"${PROJECT_BINARY_DIR}/config/systemd/install/dualarm.service\" @ONLY)
" COMPONENT systemd)
install(FILES ${PROJECT_BINARY_DIR}/config/systemd/install/dualarm.service
        DESTINATION ${DUALARM_SYSTEMD_UNIT_DIR} COMPONENT systemd)
