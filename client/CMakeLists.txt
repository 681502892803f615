# qprio: the CLI (taxi benchmark, replay, JUnit record, prioritize).
file(GLOB_RECURSE QPRIO_CLIENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM QPRIO_CLIENT_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(qprio_client STATIC ${QPRIO_CLIENT_SOURCES})
target_include_directories(qprio_client PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(qprio_client PUBLIC qprio_core CLI11::CLI11 pugixml::pugixml PkgConfig::HTTPLIB
                      nlohmann_json::nlohmann_json Threads::Threads)
add_executable(qprio main.cpp)
target_link_libraries(qprio PRIVATE qprio_client)
# The runner integrations, installed beside the CLI: PYTHONPATH=<prefix>/share/qprio/pytest pytest -p qprio_pytest,
# jest --testSequencer=<prefix>/share/qprio/jest/qprio-sequencer.js --reporters=<prefix>/share/qprio/jest/qprio-reporter.js
include(GNUInstallDirs)
# Both binaries (qpriod is defined in server/, added before this directory): the one install rule set.
install(TARGETS qprio qpriod RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The pytest plugin is a package: its modules only (no bytecode a run from the source tree left).
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/pytest/qprio_pytest DESTINATION ${CMAKE_INSTALL_DATADIR}/qprio/pytest
        FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/jest/qprio-sequencer.js ${CMAKE_CURRENT_SOURCE_DIR}/jest/qprio-reporter.js
              ${CMAKE_CURRENT_SOURCE_DIR}/jest/qprio-common.js
        DESTINATION ${CMAKE_INSTALL_DATADIR}/qprio/jest)
