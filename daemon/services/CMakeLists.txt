# omninav_services: the navigation services around the state machine — observation (match +
# homing vector), localization, route planning, node storage — shared by omninavd's threads and
# the in-process roam bench. Links no concrete driver.
add_library(omninav_services panorama_features.cpp observation.cpp localize.cpp route_planner.cpp node_storage.cpp)
target_include_directories(omninav_services PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_services
  PUBLIC omninav_base omninav_omni_calibration omninav_vision omninav_homing omninav_statemachine omninav_storage
  omninav_localization)
omninav_target_defaults(omninav_services)
