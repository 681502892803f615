# qpriod: HTTP routes, JSON mapping, SQLite store, auth, config, logging.
file(GLOB_RECURSE QPRIOD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM QPRIOD_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(qpriod_lib STATIC ${QPRIOD_SOURCES})
target_include_directories(qpriod_lib PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(qpriod_lib PUBLIC qprio_core qprio_schema SQLite::SQLite3 spdlog::spdlog
                      PkgConfig::HTTPLIB CLI11::CLI11 nlohmann_json::nlohmann_json Threads::Threads)
add_executable(qpriod main.cpp)
target_link_libraries(qpriod PRIVATE qpriod_lib)
