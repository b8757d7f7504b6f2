# omninav_client: blocking JSON-lines client of omninavd (CLI, benchmarks, tests).
add_library(omninav_client client.cpp)
target_include_directories(omninav_client PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_client PUBLIC omninav_base nlohmann_json::nlohmann_json)
omninav_target_defaults(omninav_client)

# The omninav CLI.
add_library(omninav_cli_format format.cpp)
target_include_directories(omninav_cli_format PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_cli_format PUBLIC omninav_base omninav_protocol)
omninav_target_defaults(omninav_cli_format)
add_executable(omninav main.cpp)
target_link_libraries(omninav PRIVATE omninav_client omninav_cli_format)
omninav_target_defaults(omninav)
install(TARGETS omninav RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
