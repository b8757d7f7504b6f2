# drivers/sim/drive: the simulated CiA 402 drive (a real CANopen peer) and the lockstep runner.
add_library(omninav_sim_drive
  can_lockstep.cpp
  object_dictionary.cpp
  position_profile.cpp
  sim_drive.cpp
  wheel_plant.cpp
)
target_include_directories(omninav_sim_drive PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_sim_drive PUBLIC omninav_base omninav_can omninav_cia402)
omninav_target_defaults(omninav_sim_drive)
