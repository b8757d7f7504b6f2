omninav_add_test(test_homing LABELS unit
  SOURCES scale_homing_test.cpp ibvs_homing_test.cpp drive_law_test.cpp LIBS omninav_homing)
omninav_add_test(test_homing_metrics LABELS unit
  SOURCES waypoint_score_test.cpp grid_evaluation_test.cpp LIBS omninav_homing)
omninav_add_test(test_homing_dataset LABELS unit
  SOURCES homing_dataset_test.cpp LIBS omninav_homing_grid)
omninav_add_test(test_visual_homing LABELS unit
  SOURCES visual_homing_test.cpp LIBS omninav_homing)
