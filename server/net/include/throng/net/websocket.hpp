#pragma once
// Handing a WebSocket upgrade from the HTTP server to the net::Server (SPEC.md §11): the
// HTTP server parsed `GET /ws` with its Upgrade headers and gives up the connection; the net
// server answers the upgrade on its own thread and treats the client as a spectator session
// like any other (same limits, budget, snapshots, events).
//
//   http.upgrade_route("/ws", [&server](tcp::socket socket, http::request<...> request) {
//     server.adopt_websocket({std::move(socket), std::move(request)});
//   });

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/http/empty_body.hpp>
#include <boost/beast/http/message.hpp>

#include "throng/net/server.hpp"

namespace throng::net {

struct WebSocketUpgrade {
  // Connected, nothing pending on it; it may belong to any io_context: the server takes its
  // native handle over onto its own.
  boost::asio::ip::tcp::socket socket;
  // The upgrade request as parsed (no bytes of the connection beyond it were read).
  boost::beast::http::request<boost::beast::http::empty_body> request;
};

}  // namespace throng::net
