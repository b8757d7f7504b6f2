# tests/systemd: the shipped units, the install layout and the Debian package.
add_test(NAME systemd_units COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_units.sh
  ${PROJECT_BINARY_DIR}/systemd/local)
set_tests_properties(systemd_units PROPERTIES LABELS unit TIMEOUT 120)
set(layout ${PROJECT_BINARY_DIR} ${CMAKE_INSTALL_PREFIX} ${CMAKE_INSTALL_FULL_SYSCONFDIR}
  ${OMNINAV_SYSTEMD_UNIT_DIR})
add_test(NAME install_layout COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_install.sh ${layout})
set_tests_properties(install_layout PROPERTIES LABELS unit TIMEOUT 300)
add_test(NAME debian_package COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_install.sh ${layout} --deb)
set_tests_properties(debian_package PROPERTIES LABELS unit TIMEOUT 900 RUN_SERIAL TRUE)
