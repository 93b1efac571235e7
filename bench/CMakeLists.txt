# Google Benchmark programs: one executable per bench/*_bench.cpp.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE echotwin_server echotwin_core echotwin_protocol benchmark::benchmark_main)
endforeach()
