# Embeds schema/NNN_name.sql into the binary as an ordered list of migrations.
file(GLOB QPRIO_MIGRATIONS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/[0-9][0-9][0-9]_*.sql)
list(SORT QPRIO_MIGRATIONS)
# A ';' inside a custom command's argument would split it into separate arguments.
string(REPLACE ";" "|" QPRIO_MIGRATION_FILES "${QPRIO_MIGRATIONS}")
set(QPRIO_MIGRATIONS_CPP ${CMAKE_CURRENT_BINARY_DIR}/embedded_migrations.cpp)
add_custom_command(
  OUTPUT ${QPRIO_MIGRATIONS_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${QPRIO_MIGRATIONS_CPP} "-DFILES=${QPRIO_MIGRATION_FILES}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_migrations.cmake
  DEPENDS ${QPRIO_MIGRATIONS} ${CMAKE_CURRENT_SOURCE_DIR}/embed_migrations.cmake
  COMMENT "Embedding SQL migrations"
  VERBATIM)
add_library(qprio_schema STATIC ${QPRIO_MIGRATIONS_CPP})
target_include_directories(qprio_schema PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
