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
