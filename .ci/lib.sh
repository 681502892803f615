# Shared by the .ci stage scripts (sourced): the CMake launcher and the sanitizer runtime options.
# ccache when present (a warm cache makes re-runs fast; a fresh machine simply compiles).
cmake_launcher=()
if command -v ccache >/dev/null 2>&1; then
  cmake_launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
# Sanitizer builds: clang (the sanitizer runtimes are linked statically, so the binaries' ldd is the
# plain build's), -O1 with debug info for readable reports at a bearable speed.
# build-asan serves two stages: the ASan+UBSan suite and the fuzz targets. It is configured with
# QPRIO_FUZZ=ON, so everything also carries libFuzzer's coverage instrumentation; one instrumented
# compile of the libraries instead of two saves a full library build on CI's 2 cores.
asan_cmake_args=(-DQPRIO_SANITIZE=address,undefined -DQPRIO_FUZZ=ON)
sanitizer_cmake=(-DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g"
                 -DQPRIO_BUILD_BENCHMARKS=OFF "${cmake_launcher[@]}")
# Every finding is fatal and leaves a stack; children (qpriod, qprio started by the integration
# tests) inherit these, so a report in the daemon kills it and fails the test that started it.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1}
