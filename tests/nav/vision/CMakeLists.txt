omninav_add_test(test_vision_panorama LABELS unit
  SOURCES panorama_test.cpp LIBS omninav_vision)
omninav_add_test(test_vision_features LABELS unit
  SOURCES feature_extractor_test.cpp LIBS omninav_vision)
omninav_add_test(test_vision_matching LABELS unit
  SOURCES matcher_test.cpp outlier_rejection_test.cpp LIBS omninav_vision)
omninav_add_test(test_vision_unwrap_render LABELS unit
  SOURCES unwrap_render_test.cpp LIBS omninav_vision omninav_sim_world)
omninav_add_test(test_vision_scratch_memory LABELS unit
  SOURCES scratch_memory_test.cpp LIBS omninav_vision)
