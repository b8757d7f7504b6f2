# nav/obstacle: the local obstacle grid, its control-thread queries (no OpenCV), and the stereo
# front end that fills it (OpenCV StereoSGBM).
add_library(omninav_obstacle_grid
  path_queries.cpp
)
target_include_directories(omninav_obstacle_grid PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_obstacle_grid PUBLIC omninav_base)
omninav_target_defaults(omninav_obstacle_grid)
