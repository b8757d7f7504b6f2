omninav_add_test(test_sim_drive LABELS unit
  SOURCES sim_drive_test.cpp position_mode_test.cpp
  LIBS omninav_sim_drive)
