cmake_minimum_required(VERSION 3.25)
project(qprio VERSION 0.1.0 DESCRIPTION "CI test prioritization with pairwise Q-learning" LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(QPRIO_WERROR "Treat warnings as errors" ON)
option(QPRIO_BUILD_TESTS "Build the GoogleTest suite" ON)
option(QPRIO_BUILD_BENCHMARKS "Build the benchmark executables" ON)
# Sanitizer builds for CI (.ci/sanitizers.sh): "address,undefined" or "thread"; empty for none.
# UBSan findings are fatal (no recovery), so a report fails the test that triggered it.
set(QPRIO_SANITIZE "" CACHE STRING "Sanitizers to build with: address,undefined | thread (empty: none)")
# libFuzzer targets under tests/fuzz (clang only; .ci/fuzz.sh). Everything is then compiled with
# coverage instrumentation plus ASan and UBSan.
option(QPRIO_FUZZ "Build the libFuzzer targets (clang only)" OFF)

add_compile_options(-Wall -Wextra)
if(QPRIO_WERROR)
  add_compile_options(-Werror)
endif()

if(QPRIO_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "QPRIO_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  if(NOT QPRIO_SANITIZE)
    set(QPRIO_SANITIZE "address,undefined")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(QPRIO_SANITIZE)
  if(NOT QPRIO_SANITIZE MATCHES "^(address,undefined|undefined,address|address|undefined|thread)$")
    message(FATAL_ERROR "QPRIO_SANITIZE must be address,undefined or thread, got '${QPRIO_SANITIZE}'")
  endif()
  add_compile_options(-fsanitize=${QPRIO_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${QPRIO_SANITIZE} -fno-sanitize-recover=all)
endif()

# Reference data beside the project root; tests read it, the product never does.
set(QPRIO_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Reference data directory")

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(SQLite3 REQUIRED)
# libpq for the PostgreSQL backend (Debian: libpq-dev).
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET libpq)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(pugixml REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# simdjson On-Demand reads the API's request bodies (Debian: libsimdjson-dev).
find_package(simdjson REQUIRED)

add_subdirectory(core)
add_subdirectory(schema)
add_subdirectory(server)
add_subdirectory(client)

if(QPRIO_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(QPRIO_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(QPRIO_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
