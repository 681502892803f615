# Benchmarks: separate executables, never run by ctest.
file(GLOB QPRIO_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src IN LISTS QPRIO_BENCH_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE qprio_core qpriod_lib benchmark::benchmark)
endforeach()
