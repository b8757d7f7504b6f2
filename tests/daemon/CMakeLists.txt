# tests/daemon
omninav_add_test(test_daemon_config LABELS unit SOURCES config_test.cpp LIBS omninav_config omninav_runtime)
target_compile_definitions(test_daemon_config PRIVATE OMNINAV_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
omninav_add_test(test_daemon_protocol LABELS unit SOURCES protocol_test.cpp LIBS omninav_protocol)
omninav_add_test(test_command_server LABELS unit SOURCES command_server_test.cpp
  LIBS omninav_server omninav_client omninav_queues)
omninav_add_test(test_omninavd LABELS unit SOURCES omninavd_test.cpp
  LIBS omninav_client omninav_server)
target_compile_definitions(test_omninavd PRIVATE OMNINAV_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  OMNINAV_TEST_BUILD_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(test_omninavd omninavd omninav)
# services (daemon/services): observation, localization, planning, node storage.
foreach(svc observation localize route_planner node_storage)
  omninav_add_test(test_services_${svc} LABELS unit SOURCES services_${svc}_test.cpp
    LIBS omninav_services omninav_sim_world)
  target_compile_definitions(test_services_${svc} PRIVATE
    OMNINAV_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
# The paper's navigation through omninavd in simulation: teach by CLI/socket, goto, restart.
omninav_add_test(test_daemon_navigation LABELS sim SOURCES daemon_navigation_test.cpp
  LIBS omninav_client omninav_server)
target_compile_definitions(test_daemon_navigation PRIVATE
  OMNINAV_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}" OMNINAV_TEST_BUILD_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(test_daemon_navigation omninavd omninav)
omninav_add_test(test_vision_flags LABELS unit SOURCES vision_flags_test.cpp
  LIBS omninav_vision_flags)
omninav_add_test(test_run_record LABELS unit SOURCES run_record_test.cpp
  LIBS omninav_roam nlohmann_json::nlohmann_json omninav_opencv_vision)
# Robot mode's CAN thread (RobotDrive) against simulated drives on an in-process bus, real clock.
omninav_add_test(test_robot_drive LABELS unit SOURCES robot_drive_test.cpp
  LIBS omninav_runtime omninav_sim_drive omninav_can)
# omninavd in robot mode on vcan0 with omninav-simdrive peers (label hil_guest: inside the HIL VM).
omninav_add_test(test_omninavd_hil LABELS hil_guest TIMEOUT 600 SOURCES omninavd_hil_test.cpp
  LIBS omninav_client)
target_compile_definitions(test_omninavd_hil PRIVATE OMNINAV_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  OMNINAV_TEST_BUILD_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(test_omninavd_hil omninavd omninav omninav-simdrive)
# Robot mode's stereo obstacle thread (RobotStereo) on a rendered pair.
omninav_add_test(test_robot_stereo LABELS unit SOURCES robot_stereo_test.cpp
  LIBS omninav_runtime omninav_sim_world)
target_compile_definitions(test_robot_stereo PRIVATE OMNINAV_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The simulations' depth -> SGBM-like disparity (daemon/services/sim_stereo_mount.h).
omninav_add_test(test_sim_stereo_mount LABELS unit SOURCES sim_stereo_mount_test.cpp
  LIBS omninav_sim_world omninav_obstacle_stereo)
