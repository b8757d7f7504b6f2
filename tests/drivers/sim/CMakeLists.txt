omninav_add_test(test_sim_world LABELS unit
  SOURCES world_test.cpp
  LIBS omninav_sim_world)
target_compile_definitions(test_sim_world PRIVATE OMNINAV_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
