# echotwin: the CLI. Each subcommand is a *_cmd.cpp file that registers itself.
file(GLOB_RECURSE cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(echotwin ${cli_sources})
target_include_directories(echotwin PRIVATE ${PROJECT_SOURCE_DIR})
# echotwin_version.hpp (--version) for main.cpp alone, so a new revision rebuilds one file.
set_source_files_properties(cli/main.cpp PROPERTIES INCLUDE_DIRECTORIES ${PROJECT_BINARY_DIR}/generated)
# echotwin_server: `echotwin replay` runs the daemon's pipeline (server/replay.hpp) without sockets.
target_link_libraries(echotwin PRIVATE echotwin_server echotwin_core echotwin_protocol CLI11::CLI11 nlohmann_json::nlohmann_json)
if(TARGET echotwin_bus_types)  # `echotwin bus` with the DDS bus (server/bus/CMakeLists.txt)
  target_link_libraries(echotwin PRIVATE echotwin_bus_types)
  target_compile_definitions(echotwin PRIVATE ECHOTWIN_WITH_DDS)
endif()
