# What echotwin_build_info (/metrics, server/metrics.cpp) reports: the project's version and
# whether this build has the DDS bus. Set on that one file, so a version change rebuilds only it.
if(TARGET echotwin_bus)
  set(_echotwin_dds 1)
else()
  set(_echotwin_dds 0)
endif()
set_source_files_properties(${PROJECT_SOURCE_DIR}/server/metrics.cpp DIRECTORY ${PROJECT_SOURCE_DIR}/server
  PROPERTIES COMPILE_DEFINITIONS "ECHOTWIN_BUILD_VERSION=\"${PROJECT_VERSION}\";ECHOTWIN_BUILD_DDS=${_echotwin_dds}")
