# throng_record: session recordings (the inputs of every tick and the state hash after it) and
# their reader, for throng-server --record / --replay.
add_library(throng_record src/recording.cpp)
add_library(throng::record ALIAS throng_record)
target_include_directories(throng_record PUBLIC include)
target_link_libraries(throng_record PUBLIC throng::protocol throng::net throng::fusion throng::sim)
throng_target_defaults(throng_record)
