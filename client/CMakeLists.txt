# Client side: the network library every client uses, the renderer, the render client
# (throng-client), the load-test bots, the operator's command line (throng-operator) and the
# browser spectator's embedded page.
add_subdirectory(net)
add_subdirectory(render)
add_subdirectory(app)
add_subdirectory(bots)
add_subdirectory(operator)
add_subdirectory(web)
