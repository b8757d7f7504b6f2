add_library(omninav_base
  clock.cpp
  log.cpp
  status.cpp
)
target_include_directories(omninav_base PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_base PUBLIC Threads::Threads)
omninav_target_defaults(omninav_base)
