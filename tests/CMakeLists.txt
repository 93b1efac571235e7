find_package(GTest 1.12 CONFIG REQUIRED)
include(GoogleTest)

# Unit tests: one file per module in tests/unit/, all linked into one runner.
file(GLOB unit_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cpp)
add_executable(unit_tests ${unit_sources})
target_link_libraries(unit_tests PRIVATE echotwin_server echotwin_core echotwin_protocol GTest::gtest_main GTest::gmock)
target_compile_definitions(unit_tests PRIVATE ECHOTWIN_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
# The bus's signed commands (server/bus/auth.hpp) when the build has the bus.
if(TARGET echotwin_bus_types)
  target_link_libraries(unit_tests PRIVATE echotwin_bus_types)
  target_compile_definitions(unit_tests PRIVATE ECHOTWIN_WITH_DDS)
endif()
gtest_discover_tests(unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# Integration and external-client tests: Python (Debian's /usr/bin/python3) driving the real
# binaries over 127.0.0.1. Each tests/integration/test_*.py and tests/external/test_*.py is one test.
set(python /usr/bin/python3)
# tests/physics/test_*.py is the system-level physics suite: the product (CLI, daemon) against the
# model's equations. A test that cannot run here exits 77 and ctest reports it skipped, not passed.
file(GLOB py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_*.py
                                     ${CMAKE_CURRENT_SOURCE_DIR}/external/test_*.py
                                     ${CMAKE_CURRENT_SOURCE_DIR}/physics/test_*.py)
foreach(t ${py_tests})
  get_filename_component(name ${t} NAME_WE)
  get_filename_component(dir ${t} DIRECTORY)
  get_filename_component(kind ${dir} NAME)
  add_test(NAME ${kind}.${name} COMMAND ${python} ${t})
  set_tests_properties(${kind}.${name} PROPERTIES
    TIMEOUT 300
    SKIP_RETURN_CODE 77
    ENVIRONMENT "ECHOTWIN_BIN=${CMAKE_BINARY_DIR}/bin;ECHOTWIN_TESTS=${CMAKE_CURRENT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
endforeach()
# The longest tests start first: ctest -j orders by COST, and on a fresh machine it has no timings
# of its own yet (Testing/Temporary/CTestCostData.txt), so without these the physics suite, last in
# name order, would finish alone on one core. Seconds measured in one `ctest -j2` on a shared
# 2-core machine (load average about 14); only the order matters.
foreach(cost integration.test_console_browser=120 integration.test_console_panel=115
             physics.test_detection_reach=80 physics.test_seabed_level_l1=65 integration.test_record_replay=60
             integration.test_daemon_playback=55 integration.test_package_deb=55
             integration.test_daemon_playback_abuse=50 integration.test_render_cli=45
             integration.test_chart_daemon_s57=45 physics.test_seabed_level_l3=45 physics.test_seabed_level_l2=45)
  string(REPLACE "=" ";" cost "${cost}")
  list(GET cost 0 t)
  list(GET cost 1 s)
  if(TEST ${t})
    set_tests_properties(${t} PROPERTIES COST ${s})
  endif()
endforeach()
# scripts/demo builds the release tree: two tests that run it at once would run two builds in it.
foreach(t integration.test_demo integration.test_readme_commands)
  if(TEST ${t})
    set_tests_properties(${t} PROPERTIES RESOURCE_LOCK release_build_tree)
  endif()
endforeach()

# The output goldens (tests/golden, STYLE.md): `cmake --build --preset release --target
# regenerate_goldens` rebuilds echotwin and rewrites them; test_output_goldens.py compares.
add_custom_target(regenerate_goldens
  COMMAND ${CMAKE_COMMAND} -E env ECHOTWIN_BIN=${CMAKE_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR}/scripts/regen-goldens
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
  DEPENDS echotwin
  COMMENT "Regenerating tests/golden from the built echotwin"
  VERBATIM)
