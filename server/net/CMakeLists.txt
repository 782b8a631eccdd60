# throng_net: the server's network layer (Boost.Asio) and the bridge between the simulator and
# the wire.
add_library(throng_net
  src/server.cpp
  src/world_bridge.cpp
)
add_library(throng::net ALIAS throng_net)
target_include_directories(throng_net PUBLIC include PRIVATE src)
target_link_libraries(throng_net PUBLIC throng::protocol throng::sim Boost::headers Threads::Threads)
throng_target_defaults(throng_net)
