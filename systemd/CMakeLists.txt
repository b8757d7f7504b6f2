# systemd units, installed by cmake --install.
#
# Two renderings of each unit: build/systemd/*.{service,socket} for installation (paths under
# CMAKE_INSTALL_PREFIX) and build/systemd/local/ pointing at this build tree, which the tests feed
# to systemd-analyze (verify checks that ExecStart= exists).
set(OMNINAV_SYSTEMD_UNIT_DIR "${CMAKE_INSTALL_PREFIX}/lib/systemd/system" CACHE PATH
  "Where the systemd units are installed")
set(OMNINAV_SYSUSERS_DIR "${CMAKE_INSTALL_PREFIX}/lib/sysusers.d" CACHE PATH
  "Where the sysusers.d file is installed")

set(OMNINAV_SBINDIR ${CMAKE_INSTALL_FULL_SBINDIR})
set(OMNINAV_SYSCONFDIR ${CMAKE_INSTALL_FULL_SYSCONFDIR})
set(OMNINAV_DOCDIR ${CMAKE_INSTALL_FULL_DOCDIR})
configure_file(omninavd.service.in ${CMAKE_CURRENT_BINARY_DIR}/omninavd.service @ONLY)
configure_file(omninavd.socket.in ${CMAKE_CURRENT_BINARY_DIR}/omninavd.socket @ONLY)

set(OMNINAV_SBINDIR ${PROJECT_BINARY_DIR}/bin)
set(OMNINAV_SYSCONFDIR ${PROJECT_BINARY_DIR}/etc)
set(OMNINAV_DOCDIR ${PROJECT_SOURCE_DIR})
configure_file(omninavd.service.in ${CMAKE_CURRENT_BINARY_DIR}/local/omninavd.service @ONLY)
configure_file(omninavd.socket.in ${CMAKE_CURRENT_BINARY_DIR}/local/omninavd.socket @ONLY)

install(FILES ${CMAKE_CURRENT_BINARY_DIR}/omninavd.service ${CMAKE_CURRENT_BINARY_DIR}/omninavd.socket
  DESTINATION ${OMNINAV_SYSTEMD_UNIT_DIR})
install(FILES omninav.sysusers.conf DESTINATION ${OMNINAV_SYSUSERS_DIR} RENAME omninav.conf)
