# storage: SQLite map store (schema + migrations, nodes/edges/metadata, blobs, map files).
add_library(omninav_storage
  blob_codec.cpp
  keypoint_reader.cpp
  map_file.cpp
  map_store.cpp
  schema.cpp
  sqlite_db.cpp
  wal_checkpointer.cpp
)
target_include_directories(omninav_storage PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_storage PUBLIC omninav_base omninav_opencv_core PkgConfig::SQLITE3 Threads::Threads)
omninav_target_defaults(omninav_storage)
