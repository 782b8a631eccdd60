# throng_client_net: connect, handshake, decode and interpolate (Boost.Asio).
add_library(throng_client_net
  src/session.cpp            # the thread-safe public face
  src/session_connect.cpp    # connect, back off, reconnect, stop; timers
  src/session_control.cpp    # TCP control channel
  src/session_stream.cpp     # UDP handshake and snapshot stream
  src/snapshot_receiver.cpp  # reassembly, baselines, acks (no sockets)
  src/interpolation.cpp      # render-time world (no sockets)
  src/address.cpp            # HOST:PORT on clients' command lines
)
add_library(throng::client_net ALIAS throng_client_net)
target_include_directories(throng_client_net PUBLIC include PRIVATE src)
target_link_libraries(throng_client_net PUBLIC throng::protocol Boost::headers Threads::Threads)
throng_target_defaults(throng_client_net)
