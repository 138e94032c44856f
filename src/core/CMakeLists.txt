add_library(relight_core STATIC error.cpp math.cpp progress.cpp fileio.cpp color.cpp image.cpp
  display.cpp metrics.cpp)
target_include_directories(relight_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(relight_core PUBLIC relight_warnings PRIVATE PkgConfig::OIIO
  PkgConfig::OCIO TBB::tbb)
