# nav/map: the topological graph and Dijkstra (omninav_topo_graph, no storage), the graph kept in
# step with the SQLite store (omninav_map), and the map tools: DOT/PNG/SVG export, node report
# (omninav_map_tools).
add_library(omninav_topo_graph
  topo_graph.cpp
)
target_include_directories(omninav_topo_graph PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_topo_graph PUBLIC omninav_base)
omninav_target_defaults(omninav_topo_graph)

add_library(omninav_map
  topo_map.cpp
)
target_link_libraries(omninav_map PUBLIC omninav_topo_graph omninav_storage)
omninav_target_defaults(omninav_map)
