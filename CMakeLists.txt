cmake_minimum_required(VERSION 3.25)
project(relight VERSION 0.1.0 LANGUAGES C CXX)

# relight: fixed-view cinematic relighting (direct-to-indirect transfer).
# One library per pipeline stage; dependencies point one way:
#   core <- scene <- gather <- reference / transfer <- app; core <- sh (spherical harmonics)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(RELIGHT_BUILD_TESTS "Build the test suite" ON)
option(RELIGHT_WERROR "Treat warnings as errors" OFF)

# AddressSanitizer + UndefinedBehaviorSanitizer on every target of the project (compiled and
# linked; imported libraries stay as they are). scripts/test.sh builds the unit tests this way in
# build-asan and runs them with the options and suppressions of tests/sanitizers/. GCC 12's
# -Wmaybe-uninitialized is wrong on instrumented code (libstdc++'s <regex> in app/main.cpp): the
# Release build is the warnings' gate, so the sanitizer build does not report it.
option(RELIGHT_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(RELIGHT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined -Wno-maybe-uninitialized)
  add_link_options(-fsanitize=address,undefined)
  # Every test executable (and gtest_discover_tests' listing of it) starts through
  # scripts/sanitize_run.sh: the sanitizers' options, and the Vulkan libraries kept loaded for
  # LeakSanitizer (tests/sanitizers/keep_loaded.c says why).
  set(relight_keep_loaded ${CMAKE_BINARY_DIR}/sanitizers/keep_loaded.so)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${PROJECT_SOURCE_DIR}/scripts/sanitize_run.sh
    ${relight_keep_loaded})
endif()

# No fused multiply-add where the source has a product and a sum: the kernels that promise each
# other's bits (transfer/rows_cpu.h, transfer/f_tiles.h) rely on it on every target and -march.
add_compile_options(-ffp-contract=off)

add_library(relight_warnings INTERFACE)
target_compile_options(relight_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  -Wno-missing-field-initializers -Wno-restrict $<$<BOOL:${RELIGHT_WERROR}>:-Werror>)

find_package(embree 3 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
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
add_subdirectory(src/sh)
add_subdirectory(src/gather)
add_subdirectory(src/reference)
add_subdirectory(src/transfer)
add_subdirectory(src/env)
add_subdirectory(src/gpu)
add_subdirectory(src/ui)
add_subdirectory(src/engine)
add_subdirectory(src/app)
add_subdirectory(bench)  # bench/env.sh's helpers: relight_make_env, relight_env_frames
if(RELIGHT_SANITIZE)
  # UBSan's vptr check needs the type_info of every polymorphic class it sees; Debian's glslang
  # is built with -fno-rtti (no typeinfo for glslang::TShader and TProgram: the link fails), so
  # the one library that uses glslang goes without that check.
  target_compile_options(relight_gpu PRIVATE -fno-sanitize=vptr)
endif()

if(RELIGHT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
  if(RELIGHT_SANITIZE)
    add_library(relight_keep_loaded MODULE tests/sanitizers/keep_loaded.c)
    target_link_libraries(relight_keep_loaded PRIVATE ${CMAKE_DL_LIBS})
    set_target_properties(relight_keep_loaded PROPERTIES PREFIX "" OUTPUT_NAME keep_loaded
      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/sanitizers)
    get_property(test_targets DIRECTORY tests PROPERTY BUILDSYSTEM_TARGETS)
    foreach(t IN LISTS test_targets)
      get_target_property(type ${t} TYPE)
      if(type STREQUAL "EXECUTABLE")
        add_dependencies(${t} relight_keep_loaded)
      endif()
    endforeach()
  endif()
endif()
