# omninav-simdrive: one simulated CiA 402 drive on a SocketCAN interface (HIL, can-utils peer).
add_executable(omninav-simdrive main.cpp)
target_link_libraries(omninav-simdrive PRIVATE omninav_sim_drive omninav_can)
omninav_target_defaults(omninav-simdrive)
install(TARGETS omninav-simdrive RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
