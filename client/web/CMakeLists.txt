# throng_web_assets: the browser spectator (index.html and its ES modules), embedded into a
# C++ library so the server's HTTP port serves it (docs/spectator.md). The files are served
# as written: no bundler, no build step for the page.
# URL path|file; the content type follows from the file's extension (embed_assets.cmake).
set(THRONG_WEB_ASSETS
  "/|index.html"
  "/spectator.mjs|spectator.mjs"
  "/throng-protocol.mjs|throng-protocol.mjs"
  "/spectator-session.mjs|spectator-session.mjs"
)
set(web_files "")
foreach(entry IN LISTS THRONG_WEB_ASSETS)
  string(REPLACE "|" ";" parts "${entry}")
  list(GET parts 1 file)
  list(APPEND web_files ${CMAKE_CURRENT_SOURCE_DIR}/${file})
endforeach()
# Commas between entries: a semicolon list would be split on its way through the command.
string(JOIN "," assets_arg ${THRONG_WEB_ASSETS})

set(generated ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
add_custom_command(
  OUTPUT ${generated}
  COMMAND ${CMAKE_COMMAND} -DOUT=${generated} -DSRC_DIR=${CMAKE_CURRENT_SOURCE_DIR}
          -DASSETS=${assets_arg} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  DEPENDS ${web_files} ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  COMMENT "Embedding the browser spectator's files"
  VERBATIM)

add_library(throng_web_assets ${generated})
add_library(throng::web_assets ALIAS throng_web_assets)
target_include_directories(throng_web_assets PUBLIC include)
throng_target_defaults(throng_web_assets)
