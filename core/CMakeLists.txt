# qprio_core: the pure library (Q-learning, Taxi-v3, test prioritization, replay). No HTTP, no SQL.
file(GLOB_RECURSE QPRIO_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(qprio_core STATIC ${QPRIO_CORE_SOURCES})
target_include_directories(qprio_core PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(qprio_core PUBLIC nlohmann_json::nlohmann_json PRIVATE ZLIB::ZLIB)
target_compile_definitions(qprio_core PUBLIC QPRIO_VERSION="${PROJECT_VERSION}")
