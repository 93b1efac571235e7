# echotwin_core: units, geodesy, scene, own-ship state, charts, seabed, acoustics, echo engine.
file(GLOB_RECURSE core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)

# The embedded default scene is compiled in from scenes/default.json.
set(default_scene_json ${PROJECT_SOURCE_DIR}/scenes/default.json)
set(default_scene_cpp ${CMAKE_CURRENT_BINARY_DIR}/embedded_default_scene.cpp)
add_custom_command(
  OUTPUT ${default_scene_cpp}
  COMMAND ${CMAKE_COMMAND} -DIN=${default_scene_json} -DOUT=${default_scene_cpp}
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  DEPENDS ${default_scene_json} ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  COMMENT "Embedding scenes/default.json")

add_library(echotwin_core STATIC ${core_sources} ${default_scene_cpp})
target_include_directories(echotwin_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(echotwin_core
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE GeographicLib::GeographicLib GDAL::GDAL PNG::PNG)
