if(THRONG_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)

  # One gtest binary per module; scenario tests get a label so they can be run alone.
  function(throng_test name)
    cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
    add_executable(${name} ${T_SOURCES})
    target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
    target_compile_definitions(${name} PRIVATE THRONG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    throng_target_defaults(${name})
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABEL}"
                         TIMEOUT 900)
  endfunction()

  throng_test(throng_sim_unit_tests LABEL unit
    SOURCES unit/sim_forces_test.cpp unit/sim_world_test.cpp unit/sim_nav_test.cpp
    LIBS throng::sim)
  target_include_directories(throng_sim_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/server/sim/src)
  throng_test(throng_scene_unit_tests LABEL unit
    SOURCES unit/scene_loader_test.cpp unit/scene_camera_name_test.cpp
    LIBS throng::scene)
  throng_test(throng_sim_scenario_tests LABEL scenario
    SOURCES scenario/sim_scenarios_test.cpp
    LIBS throng::sim throng::scene)
  include(sim_gpu.cmake)  # the simulation's GPU backend against the CPU, on llvmpipe in CI
  throng_test(throng_server_tests LABEL integration
    SOURCES integration/server_cli_test.cpp
    LIBS throng::sim)
  target_compile_definitions(throng_server_tests PRIVATE
    THRONG_SERVER_EXE="$<TARGET_FILE:throng-server>")
  add_dependencies(throng_server_tests throng-server)

  include(protocol.cmake)  # protocol codec, messages, crypto; fuzz smoke runs
  include(net.cmake)       # server networking, security
  include(ops.cmake)       # metrics registry, HTTP server, /metrics and /health
  include(ws.cmake)        # WebSocket spectators: the HTTP upgrade route, sessions, limits
  include(fusion.cmake)    # camera tracks -> tracked agents and ghosts, multi-camera fusion
  include(game.cmake)      # teams of leaders, game modes (installation, herding, evacuation)
  include(director.cmake)  # the director: the whole show through Director::tick
  include(app.cmake)       # throng-server's own parts: remote cameras
  include(client.cmake)    # client library, bots, loopback and lossy-relay integration
  include(render.cmake)    # renderer: headless pixels, camera, snapshot files; its benchmark
  include(gpu.cmake)       # headless OpenGL compute: context, programs, storage buffers
  include(client_app.cmake)  # throng-client: saved snapshots, live server, bad servers
  include(e2e.cmake)       # recording format; server/vision processes: replay, remote camera
  include(tuio.cmake)      # TUIO 1.1 and show-control OSC out, received by liblo
  include(web.cmake)       # browser spectator: embedded page, JS decoder (Node), headless Chromium
  include(deploy.cmake)    # content lookup, install layout, .deb, systemd units, manifests
  # vision: each part of server/vision keeps its tests in tests/vision/*.cmake
  file(GLOB vision_test_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/vision/*.cmake)
  foreach(part ${vision_test_parts})
    include(${part})
  endforeach()

  # The force kernel must stay vectorised (GCC reports which loops it vectorised).
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_test(NAME SimKernelIsVectorised
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_vectorised.sh ${CMAKE_CXX_COMPILER}
                     ${PROJECT_SOURCE_DIR})
    set_tests_properties(SimKernelIsVectorised PROPERTIES LABELS unit TIMEOUT 300)
  endif()
endif()

if(THRONG_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(throng-bench-sim bench/bench_sim.cpp)
  target_link_libraries(throng-bench-sim PRIVATE throng::sim throng::scene benchmark::benchmark)
  target_compile_definitions(throng-bench-sim PRIVATE THRONG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  throng_target_defaults(throng-bench-sim)
  # The show's cost per tick (director: players, fusion, teams, modes) over the world's step.
  add_executable(throng-bench-show bench/bench_show.cpp)
  target_link_libraries(throng-bench-show PRIVATE throng::director throng::scene benchmark::benchmark)
  target_compile_definitions(throng-bench-show PRIVATE THRONG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  throng_target_defaults(throng-bench-show)
endif()
