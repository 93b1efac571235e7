# The Debian package: `cpack -G DEB` in a build directory (after the build) writes
# echotwin_<version>_<arch>.deb. Its Depends come from dpkg-shlibdeps on the installed binaries, so
# they name exactly the runtime libraries this build links (libgdal32, libddsc0debian when built
# with the DDS bus, ...). No maintainer scripts: the unit runs as a dynamic user (deploy/echotwind@.service).
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME echotwin)
set(CPACK_PACKAGE_VENDOR "echotwin")
set(CPACK_PACKAGE_CONTACT "echotwin maintainers <echotwin@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "networked echo-sounder simulator (daemon and command-line tools)")
set(CPACK_PACKAGE_DESCRIPTION "echotwind answers own-ship NMEA 0183 with the depth sentences, echogram and \
alarms of a navigational echo sounder, from charts and a seabed scattering model; echotwin holds the \
feed, replay, chart and bus tools.")

# The files under /etc (cmake/install.cmake) are conffiles: an upgrade keeps an operator's edits.
file(WRITE ${CMAKE_BINARY_DIR}/deb/conffiles "/etc/echotwin/echotwind-own1.json\n")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${CMAKE_BINARY_DIR}/deb/conffiles)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "cyclonedds-tools, prometheus")
set(CPACK_STRIP_FILES ON)
include(CPack)
