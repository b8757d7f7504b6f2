# omninav_config: etc/omninav*.toml -> typed structs (strict).
add_library(omninav_config config.cpp)
target_include_directories(omninav_config PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(omninav_config PRIVATE
  OMNINAV_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}/omninav")
target_link_libraries(omninav_config PUBLIC omninav_base omninav_omni_calibration
  PRIVATE PkgConfig::TOMLPLUSPLUS)
omninav_target_defaults(omninav_config)
