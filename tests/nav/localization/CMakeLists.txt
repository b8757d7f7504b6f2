omninav_add_test(test_localization LABELS unit
  SOURCES acceptance_test.cpp localizer_test.cpp
  LIBS omninav_localization)
