# nav/obstacle: the local obstacle grid, its control-thread queries (no OpenCV), and the stereo
# front end that fills it (OpenCV StereoSGBM).
add_library(omninav_obstacle_grid
  local_grid.cpp
  path_queries.cpp
)
target_include_directories(omninav_obstacle_grid PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_obstacle_grid PUBLIC omninav_base)
omninav_target_defaults(omninav_obstacle_grid)

add_library(omninav_obstacle_stereo
  stereo_geometry.cpp
  stereo_obstacles.cpp
)
target_include_directories(omninav_obstacle_stereo PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_obstacle_stereo PUBLIC omninav_obstacle_grid omninav_opencv_vision)
omninav_target_defaults(omninav_obstacle_stereo)
