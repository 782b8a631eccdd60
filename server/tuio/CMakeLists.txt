# throng_tuio: TUIO 1.1 / 2.0 and show-control OSC out to installation tools, and TUIO 2Dcur in
# from external trackers (docs/tuio.md). The encoder (agents → OSC bundles as bytes) and the
# input decoder (bytes → cursors on the floor) are pure; the sender owns the sockets, the
# pacing and a thread. Its own small OSC writer, checked against liblo (the tests' receiver and decoder):
# liblo can only send the messages it built itself, and building 5,000 of them a frame would
# cost more than the crowd's encoding.
add_library(throng_tuio
  src/encoder.cpp
  src/input.cpp
  src/osc.cpp
  src/osc_reader.cpp
  src/sender.cpp
)
add_library(throng::tuio ALIAS throng_tuio)
target_include_directories(throng_tuio PUBLIC include PRIVATE src)
target_link_libraries(throng_tuio PUBLIC throng::protocol throng::sim Threads::Threads)
throng_target_defaults(throng_tuio)
