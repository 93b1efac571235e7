# echotwind: sockets, timers, sessions, HTTP. The testable parts live in echotwin_server.
file(GLOB_RECURSE server_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER server_sources EXCLUDE REGEX "/main\\.cpp$")
list(FILTER server_sources EXCLUDE REGEX "/server/bus/")  # the optional DDS bus: its own targets (bus/)
add_library(echotwin_server STATIC ${server_sources})
target_include_directories(echotwin_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(echotwin_server PUBLIC echotwin_core echotwin_protocol Boost::headers Threads::Threads
                                             spdlog::spdlog SQLite::SQLite3)
add_executable(echotwind main.cpp)
target_link_libraries(echotwind PRIVATE echotwin_server CLI11::CLI11)
target_include_directories(echotwind PRIVATE ${PROJECT_BINARY_DIR}/generated)  # echotwin_version.hpp (--version)
# The browser console (clients/web/) compiled into the daemon: server/web_assets.hpp.
include(${PROJECT_SOURCE_DIR}/clients/web/embed.cmake)
echotwin_embed_web(echotwin_server)
# The optional DDS bus adapter (ECHOTWIN_WITH_DDS): echotwin_bus, linked into echotwind.
add_subdirectory(bus)
