omninav_add_test(test_sim_world LABELS unit
  SOURCES world_test.cpp
  LIBS omninav_sim_world)
target_compile_definitions(test_sim_world PRIVATE OMNINAV_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
omninav_add_test(test_sim_plant LABELS unit
  SOURCES robot_plant_test.cpp
  LIBS omninav_sim_world)
omninav_add_test(test_sim_render LABELS unit
  SOURCES render_test.cpp
  LIBS omninav_sim_world)
target_compile_definitions(test_sim_render PRIVATE OMNINAV_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
