# Test support shared by the unit tests and the HIL tests: the CiA 402 trace checker.
add_library(omninav_cia402_trace bus_trace_check.cpp)
target_include_directories(omninav_cia402_trace PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_cia402_trace PUBLIC omninav_can omninav_cia402)
omninav_target_defaults(omninav_cia402_trace)

omninav_add_test(test_motor LABELS unit
  SOURCES master_test.cpp bad_frames_test.cpp odometry_test.cpp canopen_frames_test.cpp
    pan_head_test.cpp bus_trace_check_test.cpp
  LIBS omninav_motor omninav_sim_drive omninav_cia402_trace)

# On vcan0 with omninav-simdrive processes and candump (label hil_guest: inside the HIL VM).
omninav_add_test(test_motor_hil LABELS hil_guest TIMEOUT 600
  SOURCES motor_hil_test.cpp
  LIBS omninav_motor omninav_cia402_trace)
add_dependencies(test_motor_hil omninav-simdrive)
