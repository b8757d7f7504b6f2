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
)
target_include_directories(omninav_sim_world PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_sim_world
  PUBLIC omninav_base omninav_opencv_core omninav_omni_calibration
  PRIVATE nlohmann_json::nlohmann_json)
omninav_target_defaults(omninav_sim_world)

add_subdirectory(drive)
