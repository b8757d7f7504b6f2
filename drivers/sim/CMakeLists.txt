# drivers/sim: see architecture.md. Targets are added as the module grows.
add_subdirectory(drive)
