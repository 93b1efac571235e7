# Google Benchmark programs: one executable per bench/*_bench.cpp.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE echotwin_server echotwin_core echotwin_protocol benchmark::benchmark_main)
endforeach()

# The daemon load program (docs/performance.md "Daemon"): echotwind and gpsd under N ships x M
# clients. Not a Google Benchmark: it drives the real daemon over 127.0.0.1.
add_executable(daemon_load ${CMAKE_CURRENT_SOURCE_DIR}/daemon_load.cpp)
target_link_libraries(daemon_load PRIVATE Boost::headers Threads::Threads)
add_dependencies(daemon_load echotwind)
