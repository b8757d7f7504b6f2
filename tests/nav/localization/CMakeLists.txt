omninav_add_test(test_localization LABELS unit
  SOURCES localizer_test.cpp
  LIBS omninav_localization)
