#pragma once
// Peer addresses as the connect token sees them: 16 bytes, IPv4 as IPv4-mapped IPv6
// (RFC 4291 §2.5.5.2), so a token issued on the TCP connection matches the UDP source.

#include <boost/asio/ip/address.hpp>

#include "throng/protocol/crypto.hpp"

namespace throng::net::detail {

inline protocol::IpAddress token_ip(const boost::asio::ip::address& a) {
  if (a.is_v4()) return protocol::ipv4_mapped(a.to_v4().to_uint());
  const auto bytes = a.to_v6().to_bytes();  // already v4-mapped for a dual-stack v4 peer
  protocol::IpAddress out{};
  for (size_t i = 0; i < out.size(); ++i) out[i] = bytes[i];
  return out;
}

}  // namespace throng::net::detail
