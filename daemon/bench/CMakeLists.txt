# omninav-bench: one executable, one file per subcommand (see bench_command.h).
add_library(omninav_bench_args args.cpp)
target_include_directories(omninav_bench_args PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_bench_args PUBLIC omninav_base)
omninav_target_defaults(omninav_bench_args)

# The simulated robot and the teach-and-roam mission (bench roam, tests/sim, the main job).
add_library(omninav_roam roam_robot.cpp roam_mission.cpp roam_plots.cpp roam_faults.cpp
  run_record.cpp)
target_include_directories(omninav_roam PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_roam
  PUBLIC omninav_base omninav_can omninav_motor omninav_sim_world omninav_sim_drive
         omninav_vision omninav_homing omninav_obstacle_stereo omninav_statemachine omninav_storage
         omninav_services
  PRIVATE omninav_opencv_vision)
omninav_target_defaults(omninav_roam)

# The grid database of `bench homing` (render or read a Vardy-layout set; tests/nav/homing).
add_library(omninav_homing_grid homing_grid.cpp)
target_include_directories(omninav_homing_grid PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_homing_grid
  PUBLIC omninav_base omninav_sim_world omninav_vision omninav_homing
  PRIVATE omninav_opencv_vision)
omninav_target_defaults(omninav_homing_grid)
if(OMNINAV_SANITIZE)
  # GCC 12 with -fsanitize warns "may be used uninitialized" inside libstdc++'s std::regex
  # (_State move constructor); a false positive in the standard library, not in this file.
  set_source_files_properties(homing_grid.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
endif()

# The vision flags shared by `bench homing` and `bench pipeline` (tests/daemon/vision_flags_test).
add_library(omninav_vision_flags vision_flags.cpp)
target_include_directories(omninav_vision_flags PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_vision_flags PUBLIC omninav_bench_args omninav_homing omninav_vision)
omninav_target_defaults(omninav_vision_flags)

add_executable(omninav-bench
  main.cpp
  bench_micro.cpp
  bench_render.cpp
  bench_homing.cpp
  homing_plots.cpp
  homing_fig6.cpp
  bench_pipeline.cpp
  bench_roam.cpp
  bench_faults.cpp
  micro_render.cpp
  bench_capture.cpp
  bench_can.cpp
  micro_can.cpp
  micro_obstacle.cpp
)
target_link_libraries(omninav-bench PRIVATE omninav_bench_args benchmark::benchmark nlohmann_json::nlohmann_json)
omninav_target_defaults(omninav-bench)
install(TARGETS omninav-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
target_link_libraries(omninav-bench PRIVATE omninav_sim_world)
target_link_libraries(omninav-bench PRIVATE omninav_homing omninav_vision omninav_homing_grid
  omninav_vision_flags)
# mission: teach-and-roam and the fault scenarios (bench_roam.cpp, bench_faults.cpp).
target_link_libraries(omninav-bench PRIVATE omninav_roam)
target_sources(omninav-bench PRIVATE bench_plot_run.cpp)
target_link_libraries(omninav-bench PRIVATE omninav_v4l2)
target_link_libraries(omninav-bench PRIVATE omninav_motor omninav_sim_drive)
# map: Dijkstra planning and localization benchmarks (nav/map, nav/localization).
target_sources(omninav-bench PRIVATE bench_plan.cpp)
target_link_libraries(omninav-bench PRIVATE omninav_topo_graph)
# statemachine: stereo obstacle pipeline and state-machine step cost (nav/obstacle, nav/statemachine).
target_sources(omninav-bench PRIVATE bench_obstacle.cpp)
target_link_libraries(omninav-bench PRIVATE omninav_obstacle_stereo omninav_statemachine)
target_sources(omninav-bench PRIVATE bench_localize.cpp bench_map_write.cpp)
target_link_libraries(omninav-bench PRIVATE omninav_localization omninav_vision omninav_sim_world)
# daemon: control-loop jitter under load, omninavd CPU/memory in simulation (daemon/runtime).
target_sources(omninav-bench PRIVATE bench_daemon.cpp)
target_link_libraries(omninav-bench PRIVATE omninav_runtime omninav_client omninav_opencv_vision
  omninav_services omninav_sim_world omninav_config)
