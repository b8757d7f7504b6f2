# Every dependency comes from a Debian 12 package (etc/dev/debian-packages.txt).
find_package(Threads REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d flann)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
pkg_check_modules(LIBV4L2 REQUIRED IMPORTED_TARGET libv4l2)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
pkg_check_modules(TOMLPLUSPLUS REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)

# OpenCV ships one CMake target per module; wrap the set we use in named interfaces so module
# CMakeLists say what they need.
add_library(omninav_opencv_core INTERFACE)
target_include_directories(omninav_opencv_core SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(omninav_opencv_core INTERFACE opencv_core opencv_imgproc opencv_imgcodecs)
add_library(omninav_opencv_vision INTERFACE)
target_link_libraries(omninav_opencv_vision INTERFACE omninav_opencv_core opencv_features2d
  opencv_calib3d opencv_flann)

# moodycamel queues are header-only; Debian installs them under /usr/include/concurrentqueue and
# /usr/include/readerwriterqueue.
find_path(CONCURRENTQUEUE_INCLUDE_DIR concurrentqueue.h PATH_SUFFIXES concurrentqueue concurrentqueue/moodycamel REQUIRED)
find_path(READERWRITERQUEUE_INCLUDE_DIR readerwriterqueue.h PATH_SUFFIXES readerwriterqueue REQUIRED)
add_library(omninav_queues INTERFACE)
target_include_directories(omninav_queues SYSTEM INTERFACE ${CONCURRENTQUEUE_INCLUDE_DIR}
  ${READERWRITERQUEUE_INCLUDE_DIR})

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()
