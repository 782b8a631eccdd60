// The WebSocket transport's pure parts (SPEC.md §11): which pages may connect, and what a
// message costs on the wire (RFC 6455 §5.2's header sizes).

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "ws_connection.hpp"
#include "ws_origin.hpp"

namespace throng::net::detail {
namespace {

TEST(WsOrigin, NoOriginIsNotABrowserPage) {
  EXPECT_TRUE(origin_allowed("", "127.0.0.1:8080", {}));
  EXPECT_TRUE(origin_allowed("", "", {}));
}

TEST(WsOrigin, SameOriginAsTheHost) {
  EXPECT_TRUE(origin_allowed("http://127.0.0.1:8080", "127.0.0.1:8080", {}));
  EXPECT_TRUE(origin_allowed("https://Show.Example", "show.example", {}));
  EXPECT_FALSE(origin_allowed("http://127.0.0.1:8081", "127.0.0.1:8080", {}));
  EXPECT_FALSE(origin_allowed("http://evil.example", "127.0.0.1:8080", {}));
  EXPECT_FALSE(origin_allowed("http://127.0.0.1:8080.evil.example", "127.0.0.1:8080", {}));
  EXPECT_FALSE(origin_allowed("http://127.0.0.1:8080", "", {}));
  EXPECT_FALSE(origin_allowed("null", "null", {}));                      // opaque: no host to match
  EXPECT_FALSE(origin_allowed("127.0.0.1:8080", "127.0.0.1:8080", {}));  // no scheme
}

TEST(WsOrigin, ListedOrAnyOrigin) {
  const std::vector<std::string> listed = {"http://kiosk.example:3000", "https://a.example"};
  EXPECT_TRUE(origin_allowed("http://kiosk.example:3000", "127.0.0.1:8080", listed));
  EXPECT_TRUE(origin_allowed("HTTPS://A.EXAMPLE", "127.0.0.1:8080", listed));
  EXPECT_FALSE(origin_allowed("http://kiosk.example", "127.0.0.1:8080", listed));
  EXPECT_FALSE(origin_allowed("http://a.example", "127.0.0.1:8080", listed));
  EXPECT_TRUE(origin_allowed("http://anything.example", "127.0.0.1:8080", {"*"}));
  EXPECT_TRUE(origin_allowed("null", "127.0.0.1:8080", {"null"}));
}

// The payload is the message plus its channel byte; RFC 6455's length field is 7 bits up to
// 125 bytes, 7 + 16 up to 65535, 7 + 64 beyond; a server's frames are not masked.
TEST(WsMessageCost, HeaderGrowsWithThePayload) {
  EXPECT_EQ(ws_message_cost(0), 1u + 2u);
  EXPECT_EQ(ws_message_cost(124), 125u + 2u);
  EXPECT_EQ(ws_message_cost(125), 126u + 4u);
  EXPECT_EQ(ws_message_cost(65534), 65535u + 4u);
  EXPECT_EQ(ws_message_cost(65535), 65536u + 10u);
  EXPECT_EQ(ws_message_cost(200'000), 200'001u + 10u);
}

}  // namespace
}  // namespace throng::net::detail
