# omninav-simcam: the simulated omnidirectional camera on a v4l2loopback device (HIL, robot mode).
add_executable(omninav-simcam main.cpp)
target_link_libraries(omninav-simcam PRIVATE omninav_sim_world omninav_v4l2 omninav_config
  omninav_bench_args omninav_base)
omninav_target_defaults(omninav-simcam)
install(TARGETS omninav-simcam RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
