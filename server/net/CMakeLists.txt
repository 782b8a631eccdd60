# throng_net: the server's network layer (Boost.Asio) and the bridge between the simulator and
# the wire. Linux only: datagrams go out with sendmmsg and come in with recvmmsg.
add_library(throng_net
  src/baselines.cpp
  src/connection.cpp
  src/control.cpp
  src/datagram_batch.cpp
  src/encode_cache.cpp
  src/interest.cpp
  src/scene_info.cpp
  src/server.cpp
  src/snapshots.cpp
  src/tick_stats.cpp
  src/track_sender.cpp
  src/udp.cpp
  src/world_bridge.cpp
  src/ws_connection.cpp
  src/ws_origin.cpp
)
add_library(throng::net ALIAS throng_net)
target_include_directories(throng_net PUBLIC include PRIVATE src)
target_link_libraries(throng_net PUBLIC throng::protocol throng::sim Boost::headers Threads::Threads)
throng_target_defaults(throng_net)
