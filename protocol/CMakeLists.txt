# echotwin_protocol: bytes <-> values, pure functions, no sockets (fuzzable with clang + libFuzzer).
file(GLOB_RECURSE protocol_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(echotwin_protocol STATIC ${protocol_sources})
target_include_directories(echotwin_protocol PUBLIC ${PROJECT_SOURCE_DIR})
# Only core's header-only value types (units.hpp, result.hpp) are used, so the library links nothing
# and the fuzz build can compile it alone.
