#include "spectator_runtime.hpp"

#include <string>
#include <utility>

#include "throng/net/websocket.hpp"
#include "throng/web/assets.hpp"

namespace throng::app {

sim::Status add_spectator_routes(ops::HttpServer& http, net::Server* server) {
  for (const web::Asset& asset : web::assets()) {
    // The bytes are static: each answer copies them, which for a few tens of kB per page load
    // is cheaper than a body type of our own.
    auto routed = http.route(std::string(asset.path), [&asset](const ops::HttpRequest&) {
      return ops::HttpResponse{200, std::string(asset.content_type), std::string(asset.body)};
    });
    if (!routed) return routed;
  }
  if (!server) return sim::Status::success();
  return http.upgrade_route(
      kSpectatorSocketPath,
      [server](boost::asio::ip::tcp::socket socket,
               boost::beast::http::request<boost::beast::http::empty_body> req) {
        server->adopt_websocket({std::move(socket), std::move(req)});
      });
}

}  // namespace throng::app
