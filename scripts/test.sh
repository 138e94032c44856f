#!/usr/bin/env bash
# The test command: install what is missing, build with tests, run the whole suite; then build
# the unit tests again with AddressSanitizer and UndefinedBehaviorSanitizer (build-asan) and run
# them there (ctest -L unit: every CPU test, the GPU tests on lavapipe too). Arguments go to the
# first ctest only. RELIGHT_TEST_SANITIZERS=0 leaves the sanitizer build out (a quicker local
# run; CI runs both).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh
cmake -S . -B build-test -G Ninja -DCMAKE_BUILD_TYPE=Release -DRELIGHT_BUILD_TESTS=ON \
  -DRELIGHT_WERROR=ON >/dev/null
cmake --build build-test
(cd build-test && ctest --output-on-failure -j"$(nproc)" "$@")

if [ "${RELIGHT_TEST_SANITIZERS:-1}" = 0 ]; then
  echo "test.sh: RELIGHT_TEST_SANITIZERS=0: the sanitizer build was left out" >&2
  exit 0
fi
# -O1 with line tables: the sanitizers' usual build (fast to compile, stacks with lines);
# NDEBUG is not defined, so RELIGHT_ASSERT's internal checks run too. Warnings are the Release
# build's gate (GCC warns wrongly on instrumented code). Options, preloads and suppressions:
# scripts/sanitize_run.sh, which starts every test binary of this build.
echo "test.sh: unit tests under AddressSanitizer + UndefinedBehaviorSanitizer (build-asan)" >&2
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
  -DRELIGHT_BUILD_TESTS=ON -DRELIGHT_SANITIZE=ON -DRELIGHT_WERROR=OFF >/dev/null
# Only the test executables (and what they run: compare_test's relight): every gtest target.
mapfile -t targets < <(sed -n 's|^include(".*/\([^/]*\)\[1\]_include\.cmake")$|\1|p' \
  build-asan/tests/CTestTestfile.cmake)
if [ ${#targets[@]} -eq 0 ]; then
  echo "test.sh: no test executable found in build-asan/tests/CTestTestfile.cmake" >&2
  exit 1
fi
cmake --build build-asan --target relight_keep_loaded "${targets[@]}"
cd build-asan
ctest --output-on-failure -j"$(nproc)" -L unit
