# drivers/camera: see architecture.md. Targets are added as the module grows.
# The FrameSource interface is header-only so the simulator and nav can use it without V4L2.
add_library(omninav_frame_source INTERFACE)
target_include_directories(omninav_frame_source INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_frame_source INTERFACE omninav_base omninav_opencv_core)

# Catadioptric calibration: shared by the renderer (drivers/sim) and the unwrap (nav/vision).
add_library(omninav_omni_calibration omni_calibration.cpp)
target_include_directories(omninav_omni_calibration PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_omni_calibration PUBLIC omninav_base)
omninav_target_defaults(omninav_omni_calibration)
