# throng-operator: one operator's command to a running server, answer on stdout (scripts,
# installers); docs/game.md, "Operators".
add_executable(throng-operator main.cpp)
target_link_libraries(throng-operator PRIVATE throng::client_net spdlog::spdlog CLI11::CLI11)
throng_target_defaults(throng-operator)
