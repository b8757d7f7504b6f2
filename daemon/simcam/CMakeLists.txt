# omninav-simcam: the simulated omni camera and stereo pair on v4l2loopback devices (HIL, robot mode).
add_executable(omninav-simcam main.cpp)
target_link_libraries(omninav-simcam PRIVATE omninav_sim_world omninav_v4l2 omninav_config
  omninav_bench_args omninav_runtime omninav_base)
omninav_target_defaults(omninav-simcam)
install(TARGETS omninav-simcam RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
