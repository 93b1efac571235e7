cmake_minimum_required(VERSION 3.25)
project(echotwin VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(ECHOTWIN_WERROR "Treat warnings as errors" OFF)
option(ECHOTWIN_BUILD_TESTS "Build the test suites" ON)
option(ECHOTWIN_BUILD_BENCH "Build the benchmarks" ON)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

add_compile_options(-Wall -Wextra)
if(ECHOTWIN_WERROR)
  add_compile_options(-Werror)
endif()

find_package(Threads REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(GDAL 3.6 CONFIG REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(PNG REQUIRED)
# GeographicLib ships no CMake config on Debian 12; its pkg-config file gives a versioned target.
find_package(PkgConfig REQUIRED)
pkg_check_modules(GEOGRAPHICLIB REQUIRED IMPORTED_TARGET geographiclib>=2.1)
add_library(GeographicLib::GeographicLib ALIAS PkgConfig::GEOGRAPHICLIB)

# --version (both binaries): the project version and the git revision read at configure time.
set(ECHOTWIN_GIT_REVISION "unknown")
find_package(Git QUIET)
if(GIT_FOUND AND EXISTS ${PROJECT_SOURCE_DIR}/.git)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --abbrev=12 WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                  OUTPUT_VARIABLE git_out OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE git_rc)
  if(git_rc EQUAL 0 AND git_out)
    set(ECHOTWIN_GIT_REVISION "${git_out}")
  endif()
endif()
# Only the two mains include it (server/ and clients/ CMakeLists), so a new revision rebuilds two files.
configure_file(cmake/version.hpp.in ${PROJECT_BINARY_DIR}/generated/echotwin_version.hpp @ONLY)

# Every module collects its own sources, so adding a file never means editing a shared list.
add_subdirectory(core)
add_subdirectory(protocol)
add_subdirectory(server)
add_subdirectory(clients)

if(ECHOTWIN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ECHOTWIN_BUILD_BENCH)
  find_package(benchmark 1.7 REQUIRED)
  add_subdirectory(bench)
endif()

# What /metrics says of the build; installing and the Debian package (docs/operations.md "Installing").
include(cmake/build_info.cmake)
include(cmake/install.cmake)
include(cmake/package.cmake)
