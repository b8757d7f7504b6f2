# Shipped configuration and worlds.
install(DIRECTORY worlds DESTINATION ${CMAKE_INSTALL_DATADIR}/omninav FILES_MATCHING PATTERN "*.json")
