cmake_minimum_required(VERSION 3.25)
project(omninav VERSION 0.1.0 LANGUAGES C CXX)

# omninav: visual topological navigation daemon (Liu, Pradalier, Pomerleau, Siegwart).
# One library per module; executables are thin mains in daemon/. Sources are listed, never globbed.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# Every executable (daemon, CLI, bench, tests) lands in build/bin so scripts find them in one place.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(OMNINAV_WERROR "Treat warnings as errors (on in CI)" OFF)
option(OMNINAV_SANITIZE "Build with sanitizers: address (ASan+UBSan) or thread" "")
option(OMNINAV_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(OMNINAV_BUILD_TESTS "Build tests" ON)

include(cmake/OmninavWarnings.cmake)
include(cmake/OmninavDeps.cmake)
include(GNUInstallDirs)

if(OMNINAV_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(drivers)
add_subdirectory(nav)
add_subdirectory(storage)
add_subdirectory(daemon)
add_subdirectory(etc)
add_subdirectory(systemd)
if(OMNINAV_BUILD_TESTS)
  add_subdirectory(tests)
endif()
