omninav_add_test(test_omni_calibration LABELS unit
  SOURCES omni_calibration_test.cpp LIBS omninav_omni_calibration)
