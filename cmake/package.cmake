# The Debian package (issue 18 item 2): `cpack -G DEB` in the build folder (or
# `cmake --build build --target package`) writes helisynth_<version>_amd64.deb from the install
# rules: bin/helisynth, share/helisynth/{schemas,problems}, and the man page generated from
# `helisynth --help` by help2man when help2man is installed. Depends is computed by
# dpkg-shlibdeps from what the binary really links (with HELISYNTH_STATIC: libc6, libnlopt0).
# tests/test_package.py (ctest -L package) builds the package and tests what it holds.

# The man page, from --help and --version. Without help2man the package is built without it.
find_program(HELISYNTH_HELP2MAN help2man)
if(HELISYNTH_HELP2MAN)
  set(HELISYNTH_MANPAGE ${PROJECT_BINARY_DIR}/man/helisynth.1.gz)
  add_custom_command(
    OUTPUT ${HELISYNTH_MANPAGE}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/man
    COMMAND ${HELISYNTH_HELP2MAN} --no-info --no-discard-stderr --section=1
            "--name=synthesise and certify observer gains of a helicopter output-feedback controller"
            --output=${PROJECT_BINARY_DIR}/man/helisynth.1 $<TARGET_FILE:helisynth>
    COMMAND gzip -9nf ${PROJECT_BINARY_DIR}/man/helisynth.1
    DEPENDS helisynth
    COMMENT "Generating the man page helisynth.1 with help2man")
  add_custom_target(helisynth_manpage ALL DEPENDS ${HELISYNTH_MANPAGE})
  install(FILES ${HELISYNTH_MANPAGE} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
else()
  message(STATUS "help2man not found: no man page (the package is built without share/man/man1/helisynth.1)")
endif()

# cpack (and `make install`) install what is built and do not build the whole tree first: the
# package test runs cpack from ctest, where building `all` would rebuild every test program.
# Build first: `cmake --build build --target helisynth helisynth_manpage && cd build && cpack -G DEB`.
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY ON)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME helisynth)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_VENDOR "helisynth")
set(CPACK_PACKAGE_CONTACT "helisynth maintainers <helisynth@example.org>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "synthesise and certify observer gains of a helicopter output-feedback controller")
set(CPACK_PACKAGE_DESCRIPTION
    "helisynth solves the LMI (31) of Li et al., Aerospace 10(8):696, 2023 (or its sound form) with a log-det barrier method, extracts the observer gains, replays the closed loop and writes a certificate; `helisynth verify` re-proves a certificate from its numbers. The bundled problems and JSON schemas are in /usr/share/helisynth.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_STRIP_FILES ON)
# Only the runtime component (no headers or archives are installed anyway).
set(CPACK_DEB_COMPONENT_INSTALL OFF)
include(CPack)
