# omninav-bench: one executable, one file per subcommand (see bench_command.h).
add_library(omninav_bench_args args.cpp)
target_include_directories(omninav_bench_args PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_bench_args PUBLIC omninav_base)
omninav_target_defaults(omninav_bench_args)

add_executable(omninav-bench
  main.cpp
  bench_micro.cpp
  bench_render.cpp
  bench_homing.cpp
  homing_grid.cpp
  homing_plots.cpp
  homing_fig6.cpp
  bench_pipeline.cpp
)
target_link_libraries(omninav-bench PRIVATE omninav_bench_args benchmark::benchmark nlohmann_json::nlohmann_json)
omninav_target_defaults(omninav-bench)
install(TARGETS omninav-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
target_link_libraries(omninav-bench PRIVATE omninav_sim_world)
target_link_libraries(omninav-bench PRIVATE omninav_homing omninav_vision)
# map: Dijkstra planning and localization benchmarks (nav/map, nav/localization).
target_sources(omninav-bench PRIVATE bench_plan.cpp)
target_link_libraries(omninav-bench PRIVATE omninav_topo_graph)
# statemachine: stereo obstacle pipeline and state-machine step cost (nav/obstacle, nav/statemachine).
target_sources(omninav-bench PRIVATE bench_obstacle.cpp)
target_link_libraries(omninav-bench PRIVATE omninav_obstacle_stereo omninav_statemachine)
# daemon: control-loop jitter under load, omninavd CPU/memory in simulation (daemon/runtime).
target_sources(omninav-bench PRIVATE bench_daemon.cpp)
target_link_libraries(omninav-bench PRIVATE omninav_runtime omninav_client omninav_opencv_vision)
