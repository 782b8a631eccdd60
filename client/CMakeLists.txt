# Client side: the network library every client uses, and the load-test bots. The render
# client (issue "Render client") joins here.
add_subdirectory(net)
add_subdirectory(bots)
