# drivers/sim: the simulated world (worlds, renderers, robot plant, simulated camera).
# drivers/sim/drive (simulated CiA 402 drives) has its own CMakeLists, owned separately.
add_library(omninav_sim_world
  geometry.cpp
  texture.cpp
  world.cpp
  scene.cpp
  noise.cpp
  omni_renderer.cpp
  stereo_renderer.cpp
  floor_plan.cpp
  people.cpp
  robot_plant.cpp
  sim_frame_source.cpp
)
target_include_directories(omninav_sim_world PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_sim_world
  PUBLIC omninav_base omninav_opencv_core omninav_omni_calibration omninav_frame_source
  PRIVATE nlohmann_json::nlohmann_json)
omninav_target_defaults(omninav_sim_world)
# The per-pixel loops of the renderers and the noise are what bounds simulation speed; -O3 lets
# GCC vectorise and inline them (the rest of the tree stays at the build type's level).
set_source_files_properties(scene.cpp noise.cpp omni_renderer.cpp stereo_renderer.cpp
  PROPERTIES COMPILE_OPTIONS "-O3")

add_subdirectory(drive)
