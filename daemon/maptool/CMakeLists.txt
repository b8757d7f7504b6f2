# omninav-map: map file tool (info, export DOT/PNG/SVG, node report, copy/import, index, edits).
add_executable(omninav-map main.cpp)
target_link_libraries(omninav-map PRIVATE omninav_map_tools omninav_localization omninav_storage
  omninav_opencv_core)
omninav_target_defaults(omninav-map)
install(TARGETS omninav-map RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
