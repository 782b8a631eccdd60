# `cmake --install` layout (GNUInstallDirs; docs/operations.md):
#
#   PREFIX/bin/             throng-server, throng-vision, throng-eval, throng-calibrate  (server)
#                           throng-client, throng-bots, throng-operator                  (client)
#   PREFIX/share/throng/    scenes/, vision/, models/: what throng::paths finds next to bin/
#   PREFIX/share/doc/throng README.md, docs/*.md, SPEC.md
#   PREFIX/lib/systemd/system/  throng-server.service, throng-server@.service, throng-vision.service
#   ETC/throng/             server.env, vision.env (the units' settings; root-only: secrets)
#
# ETC is /etc for the prefixes /usr and / (the .deb), else PREFIX/etc. It is decided when the
# install runs, not at configure time, because `cmake --install --prefix P` and CPack choose the
# prefix then; the units are written then too, with the paths they will really have.
include(GNUInstallDirs)

set(THRONG_SERVER_PROGRAMS throng-server throng-vision throng-eval throng-calibrate)
set(THRONG_CLIENT_PROGRAMS throng-client throng-bots throng-operator)
install(TARGETS ${THRONG_SERVER_PROGRAMS} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        COMPONENT server)
install(TARGETS ${THRONG_CLIENT_PROGRAMS} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        COMPONENT client)

# Content, laid out as content/ (throng::paths strips "content/" from names like the default
# scene's). The trainer and the scripts that make content stay in the repository.
foreach(dir scenes vision models)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/content/${dir}
          DESTINATION ${CMAKE_INSTALL_DATADIR}/throng COMPONENT server)
endforeach()

install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/protocol/SPEC.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT server)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}
        COMPONENT server FILES_MATCHING PATTERN "*.md")

# At install time: THRONG_ETC_REL (ETC without its leading slash, so that the destination below
# is absolute and DESTDIR applies) and the units, configured with the final paths.
set(THRONG_UNITS throng-server.service throng-server@.service throng-vision.service)
set(THRONG_UNIT_STAGE ${PROJECT_BINARY_DIR}/deploy/systemd)
install(CODE "
  set(THRONG_UNITS \"${THRONG_UNITS}\")
  set(THRONG_UNIT_SOURCE \"${PROJECT_SOURCE_DIR}/deploy/systemd\")
  set(THRONG_UNIT_STAGE \"${THRONG_UNIT_STAGE}\")
  set(THRONG_BINDIR_REL \"${CMAKE_INSTALL_BINDIR}\")
  set(THRONG_DOCDIR_REL \"${CMAKE_INSTALL_DOCDIR}\")"
  CODE [[
  if(CMAKE_INSTALL_PREFIX STREQUAL "/usr" OR CMAKE_INSTALL_PREFIX STREQUAL "/")
    set(THRONG_CONFDIR "/etc/throng")
  else()
    set(THRONG_CONFDIR "${CMAKE_INSTALL_PREFIX}/etc/throng")
  endif()
  string(REGEX REPLACE "^/+" "" THRONG_ETC_REL "${THRONG_CONFDIR}")
  string(REGEX REPLACE "/throng$" "" THRONG_ETC_REL "${THRONG_ETC_REL}")
  string(REGEX REPLACE "/+$" "" THRONG_PREFIX "${CMAKE_INSTALL_PREFIX}")
  set(THRONG_BINDIR "${THRONG_PREFIX}/${THRONG_BINDIR_REL}")
  set(THRONG_DOCDIR "${THRONG_PREFIX}/${THRONG_DOCDIR_REL}")
  foreach(unit ${THRONG_UNITS})
    configure_file("${THRONG_UNIT_SOURCE}/${unit}.in" "${THRONG_UNIT_STAGE}/${unit}" @ONLY)
  endforeach()
  ]] COMPONENT server)
foreach(unit ${THRONG_UNITS})
  install(FILES ${THRONG_UNIT_STAGE}/${unit} DESTINATION lib/systemd/system COMPONENT server)
endforeach()
install(FILES ${PROJECT_SOURCE_DIR}/deploy/modules-load/throng.conf DESTINATION lib/modules-load.d
        COMPONENT server)
# Not active by default: it gives the unit the GPU and lifts MemoryDenyWriteExecute (docs/gpu.md).
install(FILES ${PROJECT_SOURCE_DIR}/deploy/systemd/gpu.conf
        DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples COMPONENT server)
install(FILES ${PROJECT_SOURCE_DIR}/deploy/config/server.env
              ${PROJECT_SOURCE_DIR}/deploy/config/vision.env
        DESTINATION "/\${THRONG_ETC_REL}/throng" COMPONENT server
        PERMISSIONS OWNER_READ OWNER_WRITE)
