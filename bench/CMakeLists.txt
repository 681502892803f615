# Benchmarks: separate executables, never run by ctest.
file(GLOB QPRIO_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src IN LISTS QPRIO_BENCH_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE qprio_core qpriod_lib benchmark::benchmark)
endforeach()
# scale_bench drives the real qpriod binary as a separate process (its RSS and CPU are read from /proc).
target_compile_definitions(scale_bench PRIVATE QPRIOD_BINARY="$<TARGET_FILE:qpriod>")
add_dependencies(scale_bench qpriod)
# store_bench's baseline: the naive row-by-row commit it measures Store::commit_cycle against.
target_sources(store_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/row_by_row_writer.cpp)
