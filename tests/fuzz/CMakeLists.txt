# Stand-alone fuzz build (scripts/fuzz): clang + libFuzzer + ASan + UBSan, with echotwin_protocol
# compiled from protocol/ alone. The protocol targets need none of the main build's packages (GDAL,
# Boost, ...); the HTTP target (ECHOTWIN_RELEASE_DIR, below) links the release build's libraries.
cmake_minimum_required(VERSION 3.25)
project(echotwin_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
get_filename_component(root ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)

# Warnings are errors only where asked (CI: .ci/run sets ECHOTWIN_WERROR, scripts/fuzz passes it).
option(ECHOTWIN_WERROR "Treat warnings as errors" OFF)
set(warn -Wall -Wextra $<$<BOOL:${ECHOTWIN_WERROR}>:-Werror>)
set(sanitize -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1)
file(GLOB_RECURSE protocol_sources CONFIGURE_DEPENDS ${root}/protocol/*.cpp)
add_library(echotwin_protocol STATIC ${protocol_sources})
target_include_directories(echotwin_protocol PUBLIC ${root})
target_compile_options(echotwin_protocol PRIVATE ${sanitize} -fsanitize=fuzzer-no-link ${warn})

add_executable(nmea_datagram_fuzz nmea_datagram_fuzz.cpp)
target_compile_options(nmea_datagram_fuzz PRIVATE ${sanitize} -fsanitize=fuzzer ${warn})
target_link_options(nmea_datagram_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(nmea_datagram_fuzz PRIVATE echotwin_protocol)

add_executable(record_file_fuzz record_file_fuzz.cpp)
target_compile_options(record_file_fuzz PRIVATE ${sanitize} -fsanitize=fuzzer ${warn})
target_link_options(record_file_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(record_file_fuzz PRIVATE echotwin_protocol)

add_executable(ping_frame_fuzz ping_frame_fuzz.cpp)
target_compile_options(ping_frame_fuzz PRIVATE ${sanitize} -fsanitize=fuzzer ${warn})
target_link_options(ping_frame_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(ping_frame_fuzz PRIVATE echotwin_protocol)

# The HTTP request path through HttpApi::handle_request (server/http_api.hpp) on a real Hub: the
# request-facing files (the route table and handlers, the request checks) are compiled here,
# instrumented; the rest of the daemon (the Hub, charts, echo engine, logbook) is
# linked from the release build's own libraries (scripts/fuzz builds them first), compiled by
# g++ against the same libstdc++. Compiling all of core and server with clang and ASan would cost
# an hour of CPU on a CI machine for code the requests never reach; what they reach is here.
set(ECHOTWIN_RELEASE_DIR "" CACHE PATH "The release build of the project (its echotwin_server and echotwin_core libraries)")
if(ECHOTWIN_RELEASE_DIR)
  find_package(Boost 1.74 REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
  find_package(spdlog REQUIRED)
  find_package(GDAL 3.6 CONFIG REQUIRED)
  find_package(SQLite3 REQUIRED)
  find_package(PNG REQUIRED)
  find_package(Threads REQUIRED)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(GEOGRAPHICLIB REQUIRED IMPORTED_TARGET geographiclib>=2.1)
  # server/control.cpp (apply_settings) comes from the release library: clang 14 does not take its
  # lambdas that capture structured bindings (C++20; clang 16 does).
  add_executable(http_request_fuzz http_request_fuzz.cpp ${root}/server/http_server.cpp ${root}/server/http_console.cpp)
  target_include_directories(http_request_fuzz PRIVATE ${root})
  target_compile_options(http_request_fuzz PRIVATE ${sanitize} -fsanitize=fuzzer ${warn})
  target_link_options(http_request_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
  # Our objects first: the archive members of the same files are then never pulled in.
  target_link_libraries(http_request_fuzz PRIVATE
    ${ECHOTWIN_RELEASE_DIR}/server/libechotwin_server.a ${ECHOTWIN_RELEASE_DIR}/core/libechotwin_core.a
    echotwin_protocol Boost::headers nlohmann_json::nlohmann_json spdlog::spdlog GDAL::GDAL SQLite::SQLite3 PNG::PNG
    PkgConfig::GEOGRAPHICLIB Threads::Threads)
endif()
