# omninav_runtime: omninavd's threads, mailboxes, control loop and systemd notification.
add_library(omninav_runtime control_loop.cpp daemon.cpp drive_inputs.cpp notify.cpp
  realtime_sim_drives.cpp robot_drive.cpp robot_stereo.cpp sim_robot.cpp sim_sensors.cpp storage_worker.cpp vision_worker.cpp)
target_include_directories(omninav_runtime PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_runtime PUBLIC omninav_base omninav_config omninav_server
  omninav_protocol omninav_queues omninav_statemachine omninav_motor omninav_can omninav_sim_drive
  omninav_sim_world omninav_services omninav_obstacle_stereo omninav_map_tools
  omninav_stereo_pair PRIVATE omninav_v4l2 omninav_opencv_vision)
omninav_target_defaults(omninav_runtime)
