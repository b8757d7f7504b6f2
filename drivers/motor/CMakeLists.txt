# drivers/motor: CANopen CiA 402 master for the wheel drives, and wheel odometry.
add_library(omninav_cia402
  canopen_frames.cpp
)
target_include_directories(omninav_cia402 PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_cia402 PUBLIC omninav_base)
omninav_target_defaults(omninav_cia402)

add_library(omninav_odometry odometry.cpp)
target_include_directories(omninav_odometry PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_odometry PUBLIC omninav_base)
omninav_target_defaults(omninav_odometry)

add_library(omninav_motor
  diff_drive_master.cpp
  pan_head.cpp
  sdo_client.cpp
)
target_include_directories(omninav_motor PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_motor PUBLIC omninav_base omninav_can omninav_cia402 omninav_odometry)
omninav_target_defaults(omninav_motor)
