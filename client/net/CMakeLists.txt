# throng_client_net: connect, handshake, decode and interpolate (Boost.Asio).
add_library(throng_client_net
  src/session.cpp
  src/interpolation.cpp
)
add_library(throng::client_net ALIAS throng_client_net)
target_include_directories(throng_client_net PUBLIC include PRIVATE src)
target_link_libraries(throng_client_net PUBLIC throng::protocol Boost::headers Threads::Threads)
throng_target_defaults(throng_client_net)
