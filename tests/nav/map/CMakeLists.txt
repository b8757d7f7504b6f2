omninav_add_test(test_topo_map LABELS unit
  SOURCES topo_graph_test.cpp topo_map_test.cpp
  LIBS omninav_map)
