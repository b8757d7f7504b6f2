# nav/homing: scale-only (Eq. 1) and IBVS (Eq. 2) homing, the differential-drive law (Eq. 4), the
# waypoint score (Eq. 3) and the grid metrics (AE, AAE, RR) of homing.md.
add_library(omninav_homing
  scale_homing.cpp
  ibvs_homing.cpp
  drive_law.cpp
  waypoint_score.cpp
  grid_evaluation.cpp
  visual_homing.cpp
)
target_include_directories(omninav_homing PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_homing PUBLIC omninav_base omninav_vision Eigen3::Eigen)
omninav_target_defaults(omninav_homing)
