omninav_add_test(test_base LABELS unit
  SOURCES latest_test.cpp triple_buffer_test.cpp clock_test.cpp status_test.cpp
  LIBS omninav_base)
