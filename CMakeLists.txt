cmake_minimum_required(VERSION 3.25)
project(relight VERSION 0.1.0 LANGUAGES C CXX)

# relight: fixed-view cinematic relighting (direct-to-indirect transfer).
# One library per pipeline stage; dependencies point one way:
#   core <- scene <- gather <- reference / transfer <- app

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(RELIGHT_BUILD_TESTS "Build the test suite" ON)
option(RELIGHT_WERROR "Treat warnings as errors" OFF)

add_library(relight_warnings INTERFACE)
target_compile_options(relight_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  -Wno-missing-field-initializers -Wno-restrict $<$<BOOL:${RELIGHT_WERROR}>:-Werror>)

find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(PkgConfig REQUIRED)
# Debian's OpenImageIO CMake config references optional packages (opencv, tools) that may be
# absent; its pkg-config file is self-contained.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
pkg_check_modules(OCIO REQUIRED IMPORTED_TARGET OpenColorIO)
find_package(nlohmann_json REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Threads REQUIRED)
find_package(Vulkan REQUIRED)
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)
find_package(glslang CONFIG REQUIRED)

add_subdirectory(src/core)
add_subdirectory(src/scene)
add_subdirectory(src/gather)
add_subdirectory(src/reference)
add_subdirectory(src/transfer)
add_subdirectory(src/gpu)
add_subdirectory(src/engine)
add_subdirectory(src/app)

if(RELIGHT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
