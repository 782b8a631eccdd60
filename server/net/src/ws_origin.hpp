#pragma once
// Which pages may open the spectator WebSocket (SPEC.md §11.1). A browser sends the page's
// origin with every WebSocket upgrade, and nothing else stops a page from anywhere, opened in
// a browser on a machine that reaches the server (the foyer's kiosk), from reading where real
// people stand. So: a request without Origin is not from a browser page and may connect; one
// whose Origin names the request's own Host is the spectator page; anything else must be
// listed (or the list holds "*").

#include <string>
#include <string_view>
#include <vector>

namespace throng::net::detail {

// `origin` and `host`: the header values ("" when absent). Allowed entries are origins as a
// browser writes them (scheme://host[:port]), compared without regard to case.
[[nodiscard]] bool origin_allowed(std::string_view origin, std::string_view host,
                                  const std::vector<std::string>& allowed);

}  // namespace throng::net::detail
