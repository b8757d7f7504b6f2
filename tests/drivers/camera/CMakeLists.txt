omninav_add_test(test_omni_calibration LABELS unit
  SOURCES omni_calibration_test.cpp LIBS omninav_omni_calibration)
omninav_add_test(test_camera LABELS unit
  SOURCES v4l2_format_test.cpp device_locator_test.cpp camera_error_test.cpp
    v4l2_camera_test.cpp stereo_pair_test.cpp
  LIBS omninav_v4l2 omninav_stereo_pair)
# On vivid and v4l2loopback: run inside the HIL VM (`ctest -L hil_guest` there, by the hil test).
omninav_add_test(test_camera_hil LABELS hil_guest TIMEOUT 240
  SOURCES v4l2_hil_test.cpp
  LIBS omninav_v4l2 omninav_stereo_pair omninav_opencv_core omninav_sim_world)
# omninav-bench capture in the VM: latency figures into build/hil/ (README "Cameras and HIL").
add_test(NAME bench_capture_loopback COMMAND omninav-bench capture --device /dev/video9 --feed
  --frames 300 --rate-hz 30 --json ${PROJECT_BINARY_DIR}/hil/bench_capture_loopback.json)
add_test(NAME bench_capture_loopback_yuyv COMMAND omninav-bench capture --device /dev/video9 --feed
  --feed-format yuyv --frames 90 --rate-hz 30
  --json ${PROJECT_BINARY_DIR}/hil/bench_capture_loopback_yuyv.json)
add_test(NAME bench_capture_vivid COMMAND omninav-bench capture --device /dev/video0 --format raw
  --frames 30 --json ${PROJECT_BINARY_DIR}/hil/bench_capture_vivid.json)
set_tests_properties(bench_capture_loopback bench_capture_loopback_yuyv bench_capture_vivid
  PROPERTIES LABELS "hil_guest;bench" TIMEOUT 120)
