omninav_add_test(test_homing LABELS unit
  SOURCES scale_homing_test.cpp ibvs_homing_test.cpp drive_law_test.cpp LIBS omninav_homing)
omninav_add_test(test_homing_metrics LABELS unit
  SOURCES waypoint_score_test.cpp grid_evaluation_test.cpp LIBS omninav_homing)
