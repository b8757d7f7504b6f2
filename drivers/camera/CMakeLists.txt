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

# Stereo pairing by timestamp: depends only on the FrameSource interface.
add_library(omninav_stereo_pair stereo_pair.cpp)
target_link_libraries(omninav_stereo_pair PUBLIC omninav_frame_source)
omninav_target_defaults(omninav_stereo_pair)

# V4L2 capture (libv4l2) and output (v4l2loopback writer).
add_library(omninav_v4l2
  camera_error.cpp
  device_locator.cpp
  v4l2_camera.cpp
  v4l2_format.cpp
  v4l2_output.cpp
)
target_link_libraries(omninav_v4l2 PUBLIC omninav_frame_source PRIVATE PkgConfig::LIBV4L2)
omninav_target_defaults(omninav_v4l2)
