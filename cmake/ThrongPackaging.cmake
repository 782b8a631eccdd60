# CPack: two Debian packages from one build (docs/operations.md):
#   throng-server  the server, throng-vision, the tools, content, docs, units, /etc/throng
#   throng-client  throng-client, throng-bots and throng-operator (GL, GLFW: not needed on a
#                  server host)
# `cpack -G DEB` in a build configured with -DTHRONG_NATIVE=OFF (a -march=native binary runs only
# on CPUs like the builder's). Depends come from dpkg-shlibdeps (dpkg-dev).
if(THRONG_NATIVE)
  message(STATUS "packages: THRONG_NATIVE=ON, so a .deb from this build runs only on CPUs like "
                 "this one; configure with -DTHRONG_NATIVE=OFF to ship")
endif()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME throng)
set(CPACK_PACKAGE_VENDOR "Throng")
set(CPACK_PACKAGE_CONTACT "Throng maintainers <throng@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Camera-tracked people leading a simulated crowd")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_OUTPUT_FILE_PREFIX ${PROJECT_BINARY_DIR}/packages)
# The install scripts see the real prefix (/usr) and DESTDIR, so /etc/throng and the units'
# paths come out as on the target system (ThrongInstall.cmake).
set(CPACK_SET_DESTDIR ON)
set(CPACK_INSTALL_PREFIX /usr)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)

set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL server client)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_SECTION net)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)

set(CPACK_DEBIAN_SERVER_PACKAGE_NAME throng-server)
set(CPACK_COMPONENT_SERVER_DESCRIPTION
    "Throng server: simulation, vision, networking\n throng-server and throng-vision with systemd units, content, tools and docs.")
# postinst creates the system user with adduser.
set(CPACK_DEBIAN_SERVER_PACKAGE_DEPENDS "adduser")
set(CPACK_DEBIAN_SERVER_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/deploy/debian/postinst ${PROJECT_SOURCE_DIR}/deploy/debian/prerm
    ${PROJECT_SOURCE_DIR}/deploy/debian/postrm ${PROJECT_SOURCE_DIR}/deploy/debian/conffiles)

set(CPACK_DEBIAN_CLIENT_PACKAGE_NAME throng-client)
set(CPACK_COMPONENT_CLIENT_DESCRIPTION
    "Throng render client, load-test bots and operator command line\n throng-client (OpenGL 3.3, window or headless EGL), throng-bots and throng-operator.")

include(CPack)
