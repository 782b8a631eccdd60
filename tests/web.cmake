# The browser spectator (client/web, docs/spectator.md): the embedded assets (C++), the
# JavaScript decoder against vectors from the C++ reference (Node), and the page in headless
# Chromium against a real throng-server (Node + chromedriver over plain WebDriver HTTP).
# Without node, or without chromium and chromedriver, the tests that need them are not
# registered (a configure message says so); deploy/install-deps.sh installs all three.

throng_test(throng_web_assets_tests LABEL unit
  SOURCES web/web_assets_test.cpp
  LIBS throng::web_assets)

# Writes the vectors the Node tests read; see web/web_vectors.cpp.
add_executable(throng-web-vectors web/web_vectors.cpp)
target_link_libraries(throng-web-vectors PRIVATE throng::protocol throng::client_net
                                                 nlohmann_json::nlohmann_json)
target_include_directories(throng-web-vectors PRIVATE ${PROJECT_SOURCE_DIR}/client/net/src)
throng_target_defaults(throng-web-vectors)

find_program(THRONG_NODE NAMES node nodejs)
find_program(THRONG_CHROMIUM NAMES chromium chromium-browser)
find_program(THRONG_CHROMEDRIVER NAMES chromedriver)

if(NOT THRONG_NODE)
  message(STATUS "web: node not found; the spectator's JavaScript and browser tests are not "
                 "registered (deploy/install-deps.sh installs nodejs)")
else()
  set(web_vectors ${CMAKE_CURRENT_BINARY_DIR}/web_vectors.json)
  add_test(NAME WebVectorsWrite COMMAND throng-web-vectors ${web_vectors})
  set_tests_properties(WebVectorsWrite PROPERTIES FIXTURES_SETUP web_vectors LABELS unit)
  add_test(NAME WebProtocolNode
           COMMAND ${THRONG_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/web/protocol.test.mjs)
  set_tests_properties(WebProtocolNode PROPERTIES
    FIXTURES_REQUIRED web_vectors LABELS unit TIMEOUT 120
    ENVIRONMENT "THRONG_WEB_VECTORS=${web_vectors}")

  # The browser test's helpers (tests/web/webdriver.mjs): bounded, and fast to fail.
  add_test(NAME WebDriverHelpersNode
           COMMAND ${THRONG_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/web/webdriver.test.mjs)
  set_tests_properties(WebDriverHelpersNode PROPERTIES LABELS unit TIMEOUT 60
    ENVIRONMENT "THRONG_SERVER_EXE=$<TARGET_FILE:throng-server>")

  if(NOT THRONG_CHROMIUM OR NOT THRONG_CHROMEDRIVER)
    message(STATUS "web: chromium or chromedriver not found; the headless browser test is not "
                   "registered (deploy/install-deps.sh installs chromium and chromium-driver)")
  else()
    add_test(NAME WebSpectatorBrowser
             COMMAND ${THRONG_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/web/browser.test.mjs)
    # RESOURCE_LOCK, not RUN_SERIAL: only another browser test must not run beside it (a
    # headless Chromium is heavy), the rest of ctest -j may.
    set_tests_properties(WebSpectatorBrowser PROPERTIES
      LABELS integration TIMEOUT 180 RESOURCE_LOCK chromium
      ENVIRONMENT "THRONG_SERVER_EXE=$<TARGET_FILE:throng-server>;THRONG_BOTS_EXE=$<TARGET_FILE:throng-bots>;THRONG_CHROMIUM=${THRONG_CHROMIUM};THRONG_CHROMEDRIVER=${THRONG_CHROMEDRIVER};THRONG_WEB_SCENE=${CMAKE_CURRENT_SOURCE_DIR}/web/spectator_scene.json")
  endif()
endif()
