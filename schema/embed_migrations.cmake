# Writes OUT: a C++ file defining qprio::schema::migrations() from the .sql FILES, in order.
set(body "// Generated from schema/*.sql by embed_migrations.cmake. Do not edit.\n#include \"migrations.h\"\n\nnamespace qprio::schema {\n\nconst std::vector<Migration>& migrations() {\n  static const std::vector<Migration> all = {\n")
foreach(file IN LISTS FILES)
  get_filename_component(name ${file} NAME_WE)
  string(SUBSTRING ${name} 0 3 number)
  math(EXPR version "${number}")
  file(READ ${file} sql)
  # Raw string delimiter chosen so no SQL text can close it early.
  set(body "${body}    {${version}, \"${name}\", R\"qprio_sql(${sql})qprio_sql\"},\n")
endforeach()
set(body "${body}  };\n  return all;\n}\n\n}  // namespace qprio::schema\n")
file(WRITE ${OUT}.tmp "${body}")
file(COPY_FILE ${OUT}.tmp ${OUT} ONLY_IF_DIFFERENT)
file(REMOVE ${OUT}.tmp)
