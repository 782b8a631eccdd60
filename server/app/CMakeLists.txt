# throng_server_app: throng-server's parts (cameras and their commands, metrics, networking,
# spectators, TUIO in and out) as a library, so that the server's main and the tests that drive
# those parts link one build of them.
add_library(throng_server_app STATIC camera_commands.cpp metrics_runtime.cpp net_runtime.cpp
                                     spectator_runtime.cpp tuio_input.cpp tuio_runtime.cpp
                                     vision_runtime.cpp)
target_include_directories(throng_server_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(throng_server_app PUBLIC throng::sim throng::scene throng::net throng::vision
                                               throng::ops throng::director throng::record
                                               throng::fusion throng::tuio spdlog::spdlog
                                               throng::paths throng::web_assets
                                               nlohmann_json::nlohmann_json CLI11::CLI11)
throng_target_defaults(throng_server_app)

add_executable(throng-server main.cpp)
target_link_libraries(throng-server PRIVATE throng_server_app)
throng_target_defaults(throng-server)

# throng-vision: one camera's vision stage as a process of its own (possibly on another host),
# sending its tracks to a throng-server over the control channel.
add_executable(throng-vision vision_main.cpp)
target_link_libraries(throng-vision PRIVATE throng::net throng::vision throng::paths throng::scene
                                            throng::protocol spdlog::spdlog CLI11::CLI11)
throng_target_defaults(throng-vision)
