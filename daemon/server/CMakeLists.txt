# omninav_protocol: the JSON-lines wire format (shared by the daemon, the CLI and the fuzzer).
add_library(omninav_protocol protocol.cpp)
target_include_directories(omninav_protocol PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_protocol PUBLIC nlohmann_json::nlohmann_json)
omninav_target_defaults(omninav_protocol)

# omninav_server: the epoll command socket, socket activation and the peer policy.
add_library(omninav_server command_server.cpp listen_socket.cpp)
target_include_directories(omninav_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_server PUBLIC omninav_base omninav_protocol PRIVATE PkgConfig::SYSTEMD)
omninav_target_defaults(omninav_server)
