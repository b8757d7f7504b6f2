# daemon: omninavd, omninav CLI, omninav-bench, omninav-simdrive (thin mains over the libraries).
add_subdirectory(bench)
add_subdirectory(maptool)
