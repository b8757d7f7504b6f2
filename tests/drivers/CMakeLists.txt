add_subdirectory(base)
add_subdirectory(camera)
add_subdirectory(can)
add_subdirectory(sim)
