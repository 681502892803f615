# Embeds each backend's numbered migrations into the binary as an ordered list:
# schema/sqlite/NNN_name.sql -> qprio::schema::migrations(), schema/postgres/NNN_name.sql ->
# qprio::schema::postgres_migrations(). Each backend numbers its own versions.
set(QPRIO_MIGRATION_SOURCES)
foreach(backend IN ITEMS sqlite postgres)
  file(GLOB files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${backend}/[0-9][0-9][0-9]_*.sql)
  list(SORT files)
  # A ';' inside a custom command's argument would split it into separate arguments.
  string(REPLACE ";" "|" file_list "${files}")
  if(backend STREQUAL "sqlite")
    set(function migrations)
  else()
    set(function postgres_migrations)
  endif()
  set(out ${CMAKE_CURRENT_BINARY_DIR}/embedded_${backend}_migrations.cpp)
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DOUT=${out} "-DFILES=${file_list}" -DFUNCTION=${function}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_migrations.cmake
    DEPENDS ${files} ${CMAKE_CURRENT_SOURCE_DIR}/embed_migrations.cmake
    COMMENT "Embedding ${backend} SQL migrations"
    VERBATIM)
  list(APPEND QPRIO_MIGRATION_SOURCES ${out})
endforeach()
add_library(qprio_schema STATIC ${QPRIO_MIGRATION_SOURCES})
target_include_directories(qprio_schema PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
