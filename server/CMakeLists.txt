# qpriod: HTTP routes, JSON mapping, the SQLite and PostgreSQL stores, auth, config, logging.
file(GLOB_RECURSE QPRIOD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM QPRIOD_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)

# The dashboard's files, embedded at build time: server/ui/* and Debian's Chart.js (libjs-chart.js).
find_file(QPRIO_CHARTJS chart.min.js PATHS /usr/share/javascript/chart.js NO_DEFAULT_PATH
          DOC "Chart.js UMD build (Debian: libjs-chart.js)")
if(NOT QPRIO_CHARTJS)
  message(FATAL_ERROR "Chart.js not found at /usr/share/javascript/chart.js/chart.min.js: install libjs-chart.js "
                      "(deploy/install-deps.sh)")
endif()
file(GLOB QPRIO_UI_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ui/*.html ${CMAKE_CURRENT_SOURCE_DIR}/ui/*.css
     ${CMAKE_CURRENT_SOURCE_DIR}/ui/*.js)
list(APPEND QPRIO_UI_FILES ${QPRIO_CHARTJS})
list(SORT QPRIO_UI_FILES)
string(REPLACE ";" "|" QPRIO_UI_FILE_LIST "${QPRIO_UI_FILES}")
set(QPRIO_UI_CPP ${CMAKE_CURRENT_BINARY_DIR}/embedded_ui_assets.cpp)
add_custom_command(
  OUTPUT ${QPRIO_UI_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${QPRIO_UI_CPP} "-DFILES=${QPRIO_UI_FILE_LIST}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/ui/embed_assets.cmake
  DEPENDS ${QPRIO_UI_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/ui/embed_assets.cmake
  COMMENT "Embedding dashboard assets"
  VERBATIM)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)

add_library(qpriod_lib STATIC ${QPRIOD_SOURCES} ${QPRIO_UI_CPP})
target_include_directories(qpriod_lib PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(qpriod_lib PUBLIC qprio_core qprio_schema SQLite::SQLite3 PkgConfig::LIBPQ spdlog::spdlog
                      PkgConfig::HTTPLIB CLI11::CLI11 nlohmann_json::nlohmann_json simdjson::simdjson
                      Threads::Threads OpenSSL::Crypto)
add_executable(qpriod main.cpp)
target_link_libraries(qpriod PRIVATE qpriod_lib)
