add_executable(throng-server main.cpp camera_commands.cpp metrics_runtime.cpp net_runtime.cpp
                             spectator_runtime.cpp tuio_input.cpp tuio_runtime.cpp
                             vision_runtime.cpp)
target_link_libraries(throng-server PRIVATE throng::sim throng::scene throng::net throng::vision throng::ops
                                            throng::director throng::record throng::fusion throng::tuio spdlog::spdlog
                                            throng::paths throng::web_assets nlohmann_json::nlohmann_json
                                            CLI11::CLI11)
throng_target_defaults(throng-server)

# throng-vision: one camera's vision stage as a process of its own (possibly on another host),
# sending its tracks to a throng-server over the control channel.
add_executable(throng-vision vision_main.cpp)
target_link_libraries(throng-vision PRIVATE throng::net throng::vision throng::paths throng::scene
                                            throng::protocol spdlog::spdlog CLI11::CLI11)
throng_target_defaults(throng-vision)
