#pragma once
// Connect tokens, session keys, packet MACs and optional AEAD (libsodium). SPEC.md §4.
//
// The TCP Welcome hands the client an opaque connect token and its session key. The token is
// HMAC-SHA-256 (crypto_auth_hmacsha256) under a server secret over the session id, the client's
// IP address and an expiry; the session key is derived from the secret and the token, so the
// server keeps no per-token state before the UDP handshake. Client → server datagrams carry a
// 16-byte keyed BLAKE2b MAC (crypto_generichash) under the session key; server → client
// datagrams are optionally sealed with ChaCha20-Poly1305-IETF.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "throng/protocol/control.hpp"
#include "throng/protocol/expected.hpp"

namespace throng::protocol {

inline constexpr size_t kMacBytes = 16;
inline constexpr size_t kAeadTagBytes = 16;
inline constexpr size_t kSecretBytes = 32;

using SessionKey = std::array<uint8_t, kSessionKeyBytes>;
using Mac = std::array<uint8_t, kMacBytes>;
using Secret = std::array<uint8_t, kSecretBytes>;
using IpAddress = std::array<uint8_t, 16>;  // IPv6, or IPv4-mapped (::ffff:a.b.c.d)

// Initialises libsodium once; thread-safe. Every function below calls it.
void crypto_init();

Secret random_secret();
void random_bytes(std::span<uint8_t> out);

struct TokenContents {
  uint32_t session_id = 0;
  uint64_t expiry_unix_ms = 0;
  IpAddress client_ip{};
};

class TokenAuthority {
public:
  explicit TokenAuthority(const Secret& secret) : secret_(secret) {}
  [[nodiscard]] std::array<uint8_t, kTokenBytes> issue(const TokenContents& contents) const;
  // Checks, in this order: MAC (BadToken), expiry (ExpiredToken), address (WrongAddress).
  [[nodiscard]] Expected<TokenContents> verify(std::span<const uint8_t> token,
                                               const IpAddress& from, uint64_t now_unix_ms) const;
  [[nodiscard]] SessionKey session_key(std::span<const uint8_t, kTokenBytes> token) const;

private:
  Secret secret_;
};

Mac packet_mac(const SessionKey& key, std::span<const uint8_t> data);
bool mac_equal(const Mac& a, std::span<const uint8_t> b);  // constant time

// AEAD for server → client payloads; nonce from (direction, session, sequence). `ad` is the
// packet header, authenticated but not encrypted.
std::vector<uint8_t> aead_seal(const SessionKey& key, uint64_t nonce,
                               std::span<const uint8_t> ad, std::span<const uint8_t> plain);
Expected<std::vector<uint8_t>> aead_open(const SessionKey& key, uint64_t nonce,
                                         std::span<const uint8_t> ad,
                                         std::span<const uint8_t> sealed);

IpAddress ipv4_mapped(uint32_t host_order_ipv4);

}  // namespace throng::protocol
