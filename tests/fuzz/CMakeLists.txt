# libFuzzer targets, one per parser of untrusted input (tests/fuzz/<name>_fuzz.cpp builds <name>_fuzz,
# its seeds are tests/fuzz/corpus/<name>/). Built only with -DQPRIO_FUZZ=ON (clang); .ci/fuzz.sh runs each for a
# bounded time. Each links the one library whose parser it drives.
file(GLOB QPRIO_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp)
set(QPRIO_FUZZ_TARGETS "")
foreach(src IN LISTS QPRIO_FUZZ_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "_fuzz$" "" stem ${name})
  file(READ ${src} text)
  add_executable(${name} ${src})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  if(text MATCHES "#include \"client/")
    target_link_libraries(${name} PRIVATE qprio_client)
  elseif(text MATCHES "#include \"server/")
    target_link_libraries(${name} PRIVATE qpriod_lib)
  else()
    target_link_libraries(${name} PRIVATE qprio_core)
  endif()
  list(APPEND QPRIO_FUZZ_TARGETS ${name})
  # The seed corpus (with the regression inputs of every crash found) replayed once, as a test of the
  # sanitizer suite: a fixed parser bug that comes back fails ctest, not only the timed fuzz run.
  if(QPRIO_BUILD_TESTS)
    add_test(NAME fuzz_corpus.${stem} COMMAND ${name} -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${stem})
    set_tests_properties(fuzz_corpus.${stem} PROPERTIES LABELS unit TIMEOUT 300)
  endif()
endforeach()
add_custom_target(fuzz_targets DEPENDS ${QPRIO_FUZZ_TARGETS})
# Regenerates the decoder targets' seed blobs (not run by CI; see its header).
add_executable(make_blob_seeds ${CMAKE_CURRENT_SOURCE_DIR}/make_blob_seeds.cpp)
target_link_libraries(make_blob_seeds PRIVATE qprio_core)
