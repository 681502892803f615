# One GoogleTest executable per *_test.cpp, registered with ctest. The folder is the layer, and the layer
# gives both the label and what the test links, so neither is guessed from the source:
# - tests/core/: label `unit`, linked against qprio_core alone;
# - tests/server/: label `unit`, linked against qpriod_lib (the store's contract suites also get the
#   PostgreSQL harness, tests/support/store_fixture.h: their tests that run on a real PostgreSQL server, a
#   `/postgres` parameter and the PostgresStore and StoreCopy suites, are labelled `integration`: each
#   starts a throwaway cluster, about a second);
# - tests/client/: label `unit`, linked against qprio_client;
# - tests/integration/: label `integration`, tests that start a real qpriod or qprio process, linked
#   against everything and built after both binaries.
# A source line `// ctest-label: slow` makes the label `integration-slow`, or `slow` for an in-process suite
# (suites that take tens of seconds).
# `ctest -L unit` runs the in-process tests in seconds; `ctest -LE slow` skips the long ones.
include(GoogleTest)
set(QPRIO_TEST_LAYERS core server client integration)
set(QPRIO_TEST_SOURCES)
foreach(layer IN LISTS QPRIO_TEST_LAYERS)
  file(GLOB layer_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*_test.cpp)
  list(APPEND QPRIO_TEST_SOURCES ${layer_sources})
endforeach()
file(GLOB QPRIO_TEST_STRAYS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(QPRIO_TEST_STRAYS)
  message(FATAL_ERROR "tests belong in a layer folder (${QPRIO_TEST_LAYERS}): ${QPRIO_TEST_STRAYS}")
endif()

set(QPRIO_TEST_DEFINITIONS
  QPRIO_SHARED_DIR="${QPRIO_SHARED_DIR}"
  QPRIO_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  QPRIO_TEST_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures"
  QPRIOD_BINARY="$<TARGET_FILE:qpriod>"
  QPRIO_CLI_BINARY="$<TARGET_FILE:qprio>")

# Paths of the reference data, fixtures and binaries (no library of ours).
add_library(qprio_test_paths STATIC ${CMAKE_CURRENT_SOURCE_DIR}/support/paths.cpp)
target_include_directories(qprio_test_paths PUBLIC ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(qprio_test_paths PUBLIC GTest::gtest Threads::Threads)
target_compile_definitions(qprio_test_paths PUBLIC ${QPRIO_TEST_DEFINITIONS})

# A throwaway PostgreSQL cluster per test process (and run_command, which it starts the server with),
# for the store's contract tests and the daemon's tests on the PostgreSQL backend. The template data
# directory is initialised once per build tree and copied for each cluster.
add_library(qprio_test_postgres STATIC ${CMAKE_CURRENT_SOURCE_DIR}/support/postgres_cluster.cpp
                                       ${CMAKE_CURRENT_SOURCE_DIR}/support/run_command.cpp)
target_link_libraries(qprio_test_postgres PUBLIC qprio_test_paths PkgConfig::LIBPQ)
target_compile_definitions(qprio_test_postgres PRIVATE QPRIO_PG_TEMPLATE_DIR="${CMAKE_CURRENT_BINARY_DIR}/pg-template")

# Real qpriod / qprio processes for integration tests.
file(GLOB QPRIO_TEST_PROCESS_SUPPORT CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
list(REMOVE_ITEM QPRIO_TEST_PROCESS_SUPPORT ${CMAKE_CURRENT_SOURCE_DIR}/support/paths.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/support/postgres_cluster.cpp ${CMAKE_CURRENT_SOURCE_DIR}/support/run_command.cpp)
add_library(qprio_test_processes STATIC ${QPRIO_TEST_PROCESS_SUPPORT})
target_link_libraries(qprio_test_processes PUBLIC qprio_test_paths qprio_test_postgres PkgConfig::HTTPLIB
                      nlohmann_json::nlohmann_json)

# Our own main (GoogleTest's plus SIGPIPE ignored).
add_library(qprio_test_main STATIC ${CMAKE_CURRENT_SOURCE_DIR}/support/main/test_main.cpp)
target_link_libraries(qprio_test_main PUBLIC GTest::gtest)

set(QPRIO_POSTGRES_TESTS "*/postgres:PostgresStore.*:StoreCopy.*")
foreach(src IN LISTS QPRIO_TEST_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  get_filename_component(layer_dir ${src} DIRECTORY)
  get_filename_component(layer ${layer_dir} NAME)
  set(uses_postgres FALSE)
  file(READ ${src} text)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${src})
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE qprio_test_paths qprio_test_main)
  if(layer STREQUAL "integration")
    set(labels integration)
    target_link_libraries(${name} PRIVATE qprio_test_processes qpriod_lib qprio_client)
    add_dependencies(${name} qpriod qprio)
  else()
    set(labels unit)
    if(layer STREQUAL "client")
      target_link_libraries(${name} PRIVATE qprio_client)
    elseif(layer STREQUAL "server")
      target_link_libraries(${name} PRIVATE qpriod_lib)
      # The store's contract suites run against both backends (tests/support/store_fixture.h).
      if(text MATCHES "#include \"tests/support/(store_fixture|postgres_cluster)\\.h\"")
        target_link_libraries(${name} PRIVATE qprio_test_postgres)
        set(uses_postgres TRUE)
      endif()
    else()
      target_link_libraries(${name} PRIVATE qprio_core)
    endif()
  endif()
  # One label per test: gtest_discover_tests (CMake 3.25) splits a list of labels into separate
  # properties. ctest -L/-LE take regular expressions, so "integration-slow" is selected by
  # -L integration and by -L slow, and skipped by -LE slow.
  # An in-process suite marked slow (the replay headlines) is labelled `slow` alone, so `-L unit` stays
  # the suite of seconds it is meant to be ("unit-slow" would match the regex `unit`).
  if(text MATCHES "// ctest-label: slow")
    if(labels STREQUAL "unit")
      set(labels "slow")
    else()
      set(labels "${labels}-slow")
    endif()
  endif()
  if(uses_postgres AND labels STREQUAL "unit")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "-${QPRIO_POSTGRES_TESTS}"
                         PROPERTIES TIMEOUT 600 LABELS unit)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "${QPRIO_POSTGRES_TESTS}"
                         PROPERTIES TIMEOUT 600 LABELS integration)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS "${labels}")
  endif()
endforeach()
