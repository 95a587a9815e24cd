# Install layout and the Debian package (CPack DEB generator).
include(GNUInstallDirs)

if(TARGET omegad)
  install(TARGETS omegad omegactl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

install(FILES packaging/systemd/omegad.service packaging/systemd/omegad.socket
        DESTINATION lib/systemd/system)
install(FILES packaging/systemd/omegad.sysusers DESTINATION lib/sysusers.d RENAME omegad.conf)
install(FILES packaging/systemd/omegad.tmpfiles DESTINATION lib/tmpfiles.d RENAME omegad.conf)
install(FILES packaging/systemd/60-omegad.rules DESTINATION lib/udev/rules.d)
install(FILES config/omegad.toml DESTINATION /etc/omegad OPTIONAL)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} FILES_MATCHING PATTERN "*.md")
install(FILES config/sim.toml DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)
install(FILES services/clients/python/omegad_client.py services/clients/python/example.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/omegad/python)
# man omegad, man omegactl, man omegad.toml: gzipped at build time by
# packaging/man/CMakeLists.txt.
install(FILES ${PROJECT_BINARY_DIR}/packaging/man/omegad.8.gz
        DESTINATION ${CMAKE_INSTALL_MANDIR}/man8)
install(FILES ${PROJECT_BINARY_DIR}/packaging/man/omegactl.1.gz
        DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(FILES ${PROJECT_BINARY_DIR}/packaging/man/omegad.toml.5.gz
        DESTINATION ${CMAKE_INSTALL_MANDIR}/man5)

# The Debian package: cpack -G DEB in the build directory.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME omegad)
# A package is built for one Debian release: its dependencies are that
# release's library packages (dpkg-shlibdeps), so the release goes into the
# version as Debian's backports write it (0.1.0~bookworm1, 0.1.0~trixie1).
# The release is the build machine's (or its root's): a cross build uses the
# target's libraries of the same release, installed beside the native ones.
file(STRINGS /etc/os-release omega_os_codename REGEX "^VERSION_CODENAME=" LIMIT_COUNT 1)
string(REGEX REPLACE "^VERSION_CODENAME=\"?([a-z]*)\"?$" "\\1" omega_os_codename "${omega_os_codename}")
set(OMEGA_DEB_RELEASE "${omega_os_codename}" CACHE STRING
    "Debian release the package is built for, in its version (default: this machine's)")
if(OMEGA_DEB_RELEASE)
  set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}~${OMEGA_DEB_RELEASE}1")
else()
  set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
endif()
set(CPACK_PACKAGE_CONTACT "omegad maintainers <omegad@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "angular velocity from two MPU-9150 accelerometers")
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
    "omegad reads two MPU-9150 IMUs on one I2C bus, sampled on one GPIO trigger,\n\
and publishes the angular velocity of the body they are fixed to, computed\n\
from the difference of their accelerometers, over a Unix socket. Includes\n\
the omegactl client, systemd units and a default configuration.")
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
# Debug information stays in the build tree: it is most of the binaries' size.
set(CPACK_STRIP_FILES ON)
# Library dependencies as dpkg-shlibdeps finds them in the built binaries;
# when cross-building it needs to know which architecture's libraries to ask.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3, python3-matplotlib")  # omegactl plot
# Left empty, CPack labels a cross-built package with the build machine's
# architecture.
if(CMAKE_CROSSCOMPILING)
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64)$")
    set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
  elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^arm")
    set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE armhf)
  else()
    message(FATAL_ERROR "no Debian architecture known for ${CMAKE_SYSTEM_PROCESSOR}")
  endif()
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE})
else()
  execute_process(COMMAND dpkg --print-architecture OUTPUT_VARIABLE CPACK_DEBIAN_PACKAGE_ARCHITECTURE
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
endif()
set(OMEGA_DEB_ARCH ${CPACK_DEBIAN_PACKAGE_ARCHITECTURE}
    CACHE STRING "Debian architecture the package is labelled with (derived from the target)" FORCE)
# /etc/omegad/omegad.toml is a conffile: an upgrade keeps the user's edits.
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/packaging/deb/conffiles ${PROJECT_SOURCE_DIR}/packaging/deb/postinst
    ${PROJECT_SOURCE_DIR}/packaging/deb/prerm ${PROJECT_SOURCE_DIR}/packaging/deb/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
