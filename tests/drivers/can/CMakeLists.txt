omninav_add_test(test_can LABELS unit
  SOURCES in_process_bus_test.cpp faulty_bus_test.cpp candump_test.cpp
  LIBS omninav_can)
# SocketCAN on real vcan interfaces: run inside the HIL VM (`ctest -L hil_guest` there).
omninav_add_test(test_socketcan_hil LABELS hil_guest
  SOURCES socketcan_hil_test.cpp
  LIBS omninav_can)
