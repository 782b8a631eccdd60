# throng_scene: scene files (JSON) to throng::sim::SceneDesc, with errors that name the file
# and the JSON path of the bad field; camera names (the rule itself is the protocol's).
add_library(throng_scene src/scene_loader.cpp src/scene_cameras.cpp src/camera_name.cpp)
add_library(throng::scene ALIAS throng_scene)
target_include_directories(throng_scene PUBLIC include)
target_link_libraries(throng_scene PUBLIC throng::sim throng::protocol
                                   PRIVATE nlohmann_json::nlohmann_json)
throng_target_defaults(throng_scene)
