# nav/vision: unwrap, SIFT features, matching and geometric rejection (see feature_set.h for the
# contract with localization and storage).
add_library(omninav_vision
  panorama.cpp
  feature_extractor.cpp
  matcher.cpp
  outlier_rejection.cpp
  scratch_memory.cpp
)
target_include_directories(omninav_vision PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_vision PUBLIC omninav_base omninav_omni_calibration
  omninav_opencv_vision Eigen3::Eigen)
omninav_target_defaults(omninav_vision)
