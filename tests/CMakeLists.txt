# Unit tests live beside their stage (src/<stage>/*_test.cpp); end-to-end CLI tests here.
include(GoogleTest)

function(relight_test name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE RELIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(${name} PRIVATE relight_reference relight_transfer GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endfunction()

relight_test(core_test ${PROJECT_SOURCE_DIR}/src/core/core_test.cpp)
relight_test(scene_test ${PROJECT_SOURCE_DIR}/src/scene/scene_test.cpp
  ${PROJECT_SOURCE_DIR}/src/scene/gltf_test.cpp ${PROJECT_SOURCE_DIR}/src/scene/shot_test.cpp
  ${PROJECT_SOURCE_DIR}/src/scene/albedo_test.cpp)
relight_test(gather_test ${PROJECT_SOURCE_DIR}/src/gather/gather_test.cpp)
relight_test(reference_test ${PROJECT_SOURCE_DIR}/src/reference/pathtracer_test.cpp)
relight_test(sh_test ${PROJECT_SOURCE_DIR}/src/sh/sh_test.cpp)
target_link_libraries(sh_test PRIVATE relight_sh)

# The shading math and the row decode are defined only in the headers shared by C++ and GLSL.
add_test(NAME one_shading_definition COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/one_shading_definition.sh
  ${PROJECT_SOURCE_DIR})
set_tests_properties(one_shading_definition PROPERTIES LABELS unit)

# End-to-end: the CLI's exit codes, its one-line errors, and that nothing is left half-written.
add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:relight>
  ${PROJECT_SOURCE_DIR})
set_tests_properties(cli PROPERTIES LABELS e2e)
relight_test(transfer_test ${PROJECT_SOURCE_DIR}/src/transfer/transfer_test.cpp
  ${PROJECT_SOURCE_DIR}/src/transfer/coarse_grid_test.cpp ${PROJECT_SOURCE_DIR}/src/transfer/probes_test.cpp
  ${PROJECT_SOURCE_DIR}/src/transfer/rows_cpu_test.cpp ${PROJECT_SOURCE_DIR}/src/transfer/direct_lanes_test.cpp)
target_link_libraries(scene_test PRIVATE PkgConfig::OIIO)
relight_test(gpu_test ${PROJECT_SOURCE_DIR}/src/gpu/gpu_test.cpp)
target_link_libraries(gpu_test PRIVATE relight_gpu)
# (gpu/shadow_maps.h, tested directly, includes the shaders' shared header)
target_include_directories(gpu_test PRIVATE ${PROJECT_SOURCE_DIR}/shaders)
# Every GPU test again with lavapipe at 128-bit vectors (4-lane SIMD and subgroups, other
# generated code), one process for the whole binary so that what one test leaves behind meets
# the next. lavapipe runs 128-bit vectors by itself only on CPUs without AVX (its width is
# min(the CPU's, 256)); here the width is forced (LP_NATIVE_VECTOR_WIDTH=128) and AVX-512 held
# off (GALLIUM_OVERRIDE_CPU_CAPS=avx clears AVX-512 alone; "sse4.1", which clears AVX too and
# would be the exact emulation, stops with an illegal instruction on a Zen 4). 128-bit code with
# AVX-512, which no host runs (lavapipe takes 256 bits on an AVX-512 CPU), corrupts the heap in
# llvmpipe's raster path (issue 24: half the runs of one shadow-map test on a Zen 4 VM;
# docs/DESIGN.md "lavapipe"). A real GPU ignores both variables.
add_test(NAME gpu_lavapipe_128bit COMMAND gpu_test)
set_tests_properties(gpu_lavapipe_128bit PROPERTIES LABELS unit
  ENVIRONMENT "LP_NATIVE_VECTOR_WIDTH=128;GALLIUM_OVERRIDE_CPU_CAPS=avx")
# Issue 24's smallest reported trigger, kept: the shadow-map tests run three times over in one
# process at 128 bits (on an AVX-512 Intel host the second run of
# ShadowMapsLeaveOutTrianglesThatShadowNoShadedPoint aborted in glibc's heap checks).
add_test(NAME gpu_lavapipe_128bit_repeat COMMAND gpu_test
  --gtest_filter=GpuRelighter.ShadowMaps*:GpuRelighter.RelightersComeAndGo* --gtest_repeat=3)
set_tests_properties(gpu_lavapipe_128bit_repeat PROPERTIES LABELS unit
  ENVIRONMENT "LP_NATIVE_VECTOR_WIDTH=128;GALLIUM_OVERRIDE_CPU_CAPS=avx")
set_tests_properties(cli PROPERTIES LABELS e2e)

# The benchmark harness itself (quick mode, tiny sizes): a smoke test, not a timed test.
add_test(NAME bench_accuracy_quick COMMAND bash ${PROJECT_SOURCE_DIR}/bench/accuracy.sh --quick)
set_tests_properties(bench_accuracy_quick PROPERTIES LABELS bench
  ENVIRONMENT "RELIGHT=$<TARGET_FILE:relight>;MAKE_ENV=$<TARGET_FILE:relight_make_env>;OUT=${CMAKE_BINARY_DIR}/bench-accuracy-quick")

# compare end to end on constructed images (runs the relight binary).
relight_test(compare_test ${PROJECT_SOURCE_DIR}/tests/compare_test.cpp)
target_compile_definitions(compare_test PRIVATE RELIGHT_BINARY="$<TARGET_FILE:relight>")
target_link_libraries(compare_test PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(compare_test relight)

# Regression goldens (tests/golden, RELIGHT_UPDATE_GOLDENS=1 regenerates) and their self-test.
# embree_config_shim (LD_PRELOAD) runs relight with the Embree kernels another host's CPU selects:
# the update measures the goldens' spread across hosts with it, the self-test checks an AVX2
# host's renders. It is never instrumented (a sanitizer runtime must come first in the process).
add_library(embree_config_shim MODULE embree_config_shim.cpp)
target_link_libraries(embree_config_shim PRIVATE ${CMAKE_DL_LIBS} relight_warnings)
target_compile_options(embree_config_shim PRIVATE -fno-sanitize=all)
target_link_options(embree_config_shim PRIVATE -fno-sanitize=all)
set(golden_env "GOLDEN_EMBREE_SHIM=$<TARGET_FILE:embree_config_shim>")
add_test(NAME golden COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/golden_test.sh $<TARGET_FILE:relight>
  ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/golden)
set_tests_properties(golden PROPERTIES LABELS golden ENVIRONMENT "${golden_env}")
# The GPU goldens: skipped (exit 77), not passed, where relight finds no Vulkan device.
add_test(NAME golden_gpu COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/golden_test.sh $<TARGET_FILE:relight>
  ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/golden-gpu)
set_tests_properties(golden_gpu PROPERTIES LABELS golden SKIP_RETURN_CODE 77
  ENVIRONMENT "${golden_env};GOLDEN_CASES=relight_cornell_gpu relight_cornell_gpu_maps")
add_test(NAME golden_selftest COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/golden_selftest.sh $<TARGET_FILE:relight>
  ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/golden-selftest)
set_tests_properties(golden_selftest PROPERTIES LABELS golden ENVIRONMENT "${golden_env}")
# Relit frames against path-traced references, tolerances from measured variance.
add_test(NAME accuracy_vs_reference COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/accuracy_test.sh $<TARGET_FILE:relight>
  ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/accuracy)
set_tests_properties(accuracy_vs_reference PROPERTIES LABELS accuracy
  ENVIRONMENT "MAKE_ENV=$<TARGET_FILE:relight_make_env>")
# The time-against-error sweep harness, quick mode (a smoke test of the harness, not timed).
add_test(NAME bench_sweep_quick COMMAND bash ${PROJECT_SOURCE_DIR}/bench/sweep.sh --quick)
set_tests_properties(bench_sweep_quick PROPERTIES LABELS bench
  ENVIRONMENT "RELIGHT=$<TARGET_FILE:relight>;OUT=${CMAKE_BINARY_DIR}/bench-sweep-quick")

# The frame engine (src/engine) and the GPU path's light cache (plain C++, no device needed).
relight_test(engine_test ${PROJECT_SOURCE_DIR}/src/engine/frame_engine_test.cpp
  ${PROJECT_SOURCE_DIR}/src/engine/levels_test.cpp ${PROJECT_SOURCE_DIR}/src/gpu/light_cache_test.cpp)
target_link_libraries(engine_test PRIVATE relight_engine)
target_include_directories(engine_test PRIVATE ${PROJECT_SOURCE_DIR}/shaders)  # (light_cache.h: GpuLight)
# Every harness fails when relight fails: each run with a relight that exits 1 and with one that
# writes black images (black_exr blackens an EXR in place, keeping its size, channels and header).
add_executable(black_exr fake_relight/black_exr.cpp)
target_link_libraries(black_exr PRIVATE PkgConfig::OIIO relight_warnings)
add_test(NAME harness_fails_on_broken_relight COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/harness_fail_test.sh
  $<TARGET_FILE:relight> $<TARGET_FILE:black_exr> ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/harness-fail)
set_tests_properties(harness_fails_on_broken_relight PROPERTIES LABELS harness ENVIRONMENT "${golden_env}")

# The interactive session's model (src/ui: rig edits, undo, saving, replayed events).
relight_test(session_test ${PROJECT_SOURCE_DIR}/src/ui/session_test.cpp)
target_link_libraries(session_test PRIVATE relight_ui_model)

# The interactive session under Xvfb (replayed events, screenshots, one xdotool session);
# skipped, and reported so, without xvfb-run or xdotool.
add_executable(view_test ${CMAKE_CURRENT_SOURCE_DIR}/view_test.cpp)
target_include_directories(view_test PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(view_test PRIVATE RELIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RELIGHT_BINARY="$<TARGET_FILE:relight>")
target_link_libraries(view_test PRIVATE relight_ui PkgConfig::OIIO GTest::gtest_main)
add_dependencies(view_test relight)
gtest_discover_tests(view_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS gui TIMEOUT 300
  SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")

# Environment PRT (issue 27): SH transfer against the path tracer, rotation, swaps, the file.
relight_test(env_test ${PROJECT_SOURCE_DIR}/src/env/env_test.cpp)
target_link_libraries(env_test PRIVATE relight_env relight_engine relight_sh relight_gpu)

# CPCA compression of the environment transfer (issue 27, item 4): exactness, error against size,
# against plain SH truncation, per-frame time.
relight_test(cpca_test ${PROJECT_SOURCE_DIR}/src/env/cpca_test.cpp)
target_link_libraries(cpca_test PRIVATE relight_env relight_engine relight_sh)

# The environment benchmark's harness, quick mode (bench/env.sh: tiny films, two scenes, two maps;
# a smoke test of the harness, not timed; needs blender-data's maps, scripts/bootstrap.sh).
add_test(NAME bench_env_quick COMMAND bash ${PROJECT_SOURCE_DIR}/bench/env.sh --quick)
set_tests_properties(bench_env_quick PROPERTIES LABELS bench TIMEOUT 300
  ENVIRONMENT "RELIGHT=$<TARGET_FILE:relight>;MAKE_ENV=$<TARGET_FILE:relight_make_env>;ENV_FRAMES=$<TARGET_FILE:relight_env_frames>;OUT=${CMAKE_BINARY_DIR}/bench-env-quick")
