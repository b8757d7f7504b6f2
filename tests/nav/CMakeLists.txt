# tests/nav
add_subdirectory(vision)
add_subdirectory(homing)
