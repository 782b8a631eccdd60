# Client side: the network library every client uses, the renderer, the render client
# (throng-client) and the load-test bots.
add_subdirectory(net)
add_subdirectory(render)
add_subdirectory(app)
add_subdirectory(bots)
