# nav/statemachine: the navigation state machine (pure step function) and its control laws.
add_library(omninav_statemachine
  motion_laws.cpp
  params.cpp
  step.cpp
)
target_include_directories(omninav_statemachine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_statemachine PUBLIC omninav_base omninav_obstacle_grid)
omninav_target_defaults(omninav_statemachine)
