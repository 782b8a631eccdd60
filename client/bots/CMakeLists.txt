# throng-bots: many clients in one process for load tests.
add_executable(throng-bots
  main.cpp
  swarm.cpp    # sessions, ramp, scripted players, polling
  report.cpp   # aggregation, JSON and text
)
target_link_libraries(throng-bots PRIVATE throng::client_net nlohmann_json::nlohmann_json
                                          spdlog::spdlog CLI11::CLI11)
throng_target_defaults(throng-bots)
