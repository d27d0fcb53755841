# dualarm::config — the YAML files (robot models, targets, object data sheets, tag layouts) read
# into plain structs, validated at load; errors name the file and the field. One YAML field reader
# for every file format (yaml_fields.hpp; its header uses yaml-cpp, hence PUBLIC). Start-up only,
# never on the cycle.
file(GLOB DUALARM_CONFIG_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(dualarm_config ${DUALARM_CONFIG_SOURCES})
add_library(dualarm::config ALIAS dualarm_config)
target_include_directories(dualarm_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dualarm_config PUBLIC dualarm::control yaml-cpp PRIVATE dualarm_warnings)
