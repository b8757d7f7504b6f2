# Shipped configuration, worlds, and the Debian package (CPack).
install(DIRECTORY worlds DESTINATION ${CMAKE_INSTALL_DATADIR}/omninav FILES_MATCHING PATTERN "*.json")
# Configuration goes to the real /etc even when the prefix is /usr (GNUInstallDirs' full path).
install(FILES omninav.toml omninav-sim.toml DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/omninav)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
# The build tree's copy, so the units rendered for the build tree (build/systemd/local) point at
# an existing config.
configure_file(omninav.toml ${PROJECT_BINARY_DIR}/etc/omninav/omninav.toml COPYONLY)
configure_file(omninav-sim.toml ${PROJECT_BINARY_DIR}/etc/omninav/omninav-sim.toml COPYONLY)

# cpack -G DEB (from the build folder) builds omninav_<version>_<arch>.deb.
set(CPACK_PACKAGE_NAME omninav)
set(CPACK_PACKAGE_VENDOR "omninav")
set(CPACK_PACKAGE_CONTACT "omninav maintainers <omninav@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
  "visual topological navigation daemon (omnidirectional camera, CiA 402 drives, systemd)")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
# The package installs where the build was configured for (paths are compiled in): configure
# with -DCMAKE_INSTALL_PREFIX=/usr for a robot package.
set(CPACK_PACKAGING_INSTALL_PREFIX ${CMAKE_INSTALL_PREFIX})
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "can-utils, v4l-utils, opencv-doc")
configure_file(debian/postinst.in ${PROJECT_BINARY_DIR}/debian/postinst @ONLY)
configure_file(debian/prerm.in ${PROJECT_BINARY_DIR}/debian/prerm @ONLY)
configure_file(debian/conffiles.in ${PROJECT_BINARY_DIR}/debian/conffiles @ONLY)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${PROJECT_BINARY_DIR}/debian/postinst
  ${PROJECT_BINARY_DIR}/debian/prerm ${PROJECT_BINARY_DIR}/debian/conffiles)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
