# daemon: omninavd, omninav CLI, omninav-bench, omninav-simdrive, omninav-simcam (thin mains over
# the libraries).
add_subdirectory(services)
add_subdirectory(config)
add_subdirectory(server)
add_subdirectory(cli)
add_subdirectory(runtime)
add_subdirectory(omninavd)
add_subdirectory(bench)
add_subdirectory(simdrive)
add_subdirectory(simcam)
add_subdirectory(maptool)
