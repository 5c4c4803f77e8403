# results_db: the one writer of the SQLite results database (docs/formats.md, "Results database").
find_package(SQLite3 REQUIRED)

file(GLOB results_db_migrations CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/migrations/*.sql)
set(results_db_embedded ${CMAKE_CURRENT_BINARY_DIR}/generated/results_db_sql.cpp)
add_custom_command(
  OUTPUT ${results_db_embedded}
  COMMAND ${CMAKE_COMMAND} -DSCHEMA=${CMAKE_CURRENT_SOURCE_DIR}/schema.sql
          -DMIGRATIONS_DIR=${CMAKE_CURRENT_SOURCE_DIR}/migrations -DOUTPUT=${results_db_embedded}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_sql.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/schema.sql ${results_db_migrations}
          ${CMAKE_CURRENT_SOURCE_DIR}/embed_sql.cmake
  COMMENT "Embedding the results_db schema and migrations"
  VERBATIM)

# a layer above core/io (fineflow_layer, the top-level CMakeLists.txt)
fineflow_layer(fineflow_results_db results_db SOURCES results_db.cpp ingest.cpp ${results_db_embedded}
  USES fineflow_io SQLite::SQLite3)
