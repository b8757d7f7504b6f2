# tests/storage
omninav_add_test(test_map_store LABELS unit
  SOURCES map_store_test.cpp map_file_test.cpp blob_codec_test.cpp migration_test.cpp
    wal_checkpointer_test.cpp
  LIBS omninav_storage)
omninav_add_test(test_map_store_crash LABELS unit TIMEOUT 240
  SOURCES crash_test.cpp
  LIBS omninav_storage)
