# drivers/can: the CanBus interface and its backends (SocketCAN, in-process bus, fault wrapper).
add_library(omninav_can
  can_bus.cpp
  candump.cpp
  faulty_bus.cpp
  in_process_bus.cpp
  socketcan_bus.cpp
)
target_include_directories(omninav_can PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_can PUBLIC omninav_base)
omninav_target_defaults(omninav_can)
