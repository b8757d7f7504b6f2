# tests/nav
add_subdirectory(vision)
add_subdirectory(homing)
add_subdirectory(map)
add_subdirectory(localization)
omninav_add_test(test_statemachine LABELS unit
  SOURCES statemachine/transitions_test.cpp statemachine/phases_test.cpp
    statemachine/closed_loop_test.cpp statemachine/recovery_test.cpp statemachine/lost_test.cpp
  LIBS omninav_statemachine)
omninav_add_test(test_obstacle_grid LABELS unit
  SOURCES obstacle/path_queries_test.cpp
  LIBS omninav_obstacle_grid)
omninav_add_test(test_stereo_obstacles LABELS unit
  SOURCES obstacle/stereo_obstacles_test.cpp obstacle/aloe_test.cpp obstacle/local_grid_test.cpp
    obstacle/moving_cells_test.cpp
  LIBS omninav_obstacle_stereo)
omninav_add_test(test_obstacle_sim_stereo LABELS unit
  SOURCES obstacle/sim_stereo_test.cpp
  LIBS omninav_obstacle_stereo omninav_sim_world)
omninav_add_test(test_statemachine_no_alloc LABELS unit
  SOURCES statemachine/no_alloc_test.cpp
  LIBS omninav_statemachine)
omninav_add_test(test_statemachine_stereo_loop LABELS sim
  SOURCES statemachine/stereo_closed_loop_test.cpp
  LIBS omninav_statemachine omninav_obstacle_stereo omninav_sim_world)
target_compile_definitions(test_statemachine_stereo_loop PRIVATE
  OMNINAV_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
