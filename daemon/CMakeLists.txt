# daemon: omninavd, omninav CLI, omninav-bench, omninav-simdrive (thin mains over the libraries).
add_subdirectory(config)
add_subdirectory(server)
add_subdirectory(cli)
add_subdirectory(runtime)
add_subdirectory(omninavd)
add_subdirectory(bench)
