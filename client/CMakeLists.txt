# qprio: the CLI (taxi benchmark, replay, JUnit record, prioritize).
file(GLOB_RECURSE QPRIO_CLIENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM QPRIO_CLIENT_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(qprio_client STATIC ${QPRIO_CLIENT_SOURCES})
target_include_directories(qprio_client PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(qprio_client PUBLIC qprio_core CLI11::CLI11 pugixml::pugixml PkgConfig::HTTPLIB
                      nlohmann_json::nlohmann_json Threads::Threads)
add_executable(qprio main.cpp)
target_link_libraries(qprio PRIVATE qprio_client)
