# One GoogleTest executable per *_test.cpp; every test is registered with ctest.
include(GoogleTest)
file(GLOB QPRIO_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
file(GLOB QPRIO_TEST_SUPPORT CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(qprio_test_support STATIC ${QPRIO_TEST_SUPPORT})
target_include_directories(qprio_test_support PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(qprio_test_support PUBLIC qprio_core qpriod_lib qprio_client GTest::gtest Threads::Threads)
target_compile_definitions(qprio_test_support PUBLIC
  QPRIO_SHARED_DIR="${QPRIO_SHARED_DIR}"
  QPRIO_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  QPRIO_TEST_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures"
  QPRIOD_BINARY="$<TARGET_FILE:qpriod>"
  QPRIO_CLI_BINARY="$<TARGET_FILE:qprio>")
# Our own main (GoogleTest's plus SIGPIPE ignored), kept out of the support glob.
add_library(qprio_test_main STATIC ${CMAKE_CURRENT_SOURCE_DIR}/support/main/test_main.cpp)
target_link_libraries(qprio_test_main PUBLIC GTest::gtest)
foreach(src IN LISTS QPRIO_TEST_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE qprio_test_support qprio_test_main)
  add_dependencies(${name} qpriod qprio)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()
