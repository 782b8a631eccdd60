// Connect tokens, session keys, MACs and AEAD on libsodium (SPEC.md §4.2).
//
// Token layout (76 bytes): nonce[16] | u32 session id | u64 expiry (Unix ms) | client IP[16] |
// HMAC-SHA-256[32] over "throng-token-v1" || the 44 bytes before it, keyed with the server
// secret. The random nonce makes every token (and so every session key) unique even when a
// session id is reissued. The session key is keyed BLAKE2b-256 of "throng-session-v1" || token
// under the same secret: the server can recompute it from the token alone.

#include "throng/protocol/crypto.hpp"

#include <sodium.h>

#include <cstdlib>
#include <cstring>
#include <mutex>

#include "throng/protocol/bytes.hpp"

namespace throng::protocol {

namespace {

constexpr size_t kNonceBytes = 16;
constexpr size_t kTokenBodyBytes = kNonceBytes + 4 + 8 + 16;  // 44: what the HMAC covers
constexpr char kTokenDomain[] = "throng-token-v1";
constexpr char kSessionDomain[] = "throng-session-v1";

static_assert(kTokenBodyBytes + crypto_auth_hmacsha256_BYTES == kTokenBytes);
static_assert(kSecretBytes == crypto_auth_hmacsha256_KEYBYTES);
static_assert(kSessionKeyBytes == crypto_aead_chacha20poly1305_ietf_KEYBYTES);
static_assert(kAeadTagBytes == crypto_aead_chacha20poly1305_ietf_ABYTES);

void token_hmac(const Secret& secret, std::span<const uint8_t> body,
                uint8_t out[crypto_auth_hmacsha256_BYTES]) {
  crypto_auth_hmacsha256_state st;
  crypto_auth_hmacsha256_init(&st, secret.data(), secret.size());
  crypto_auth_hmacsha256_update(&st, reinterpret_cast<const unsigned char*>(kTokenDomain),
                                sizeof(kTokenDomain) - 1);
  crypto_auth_hmacsha256_update(&st, body.data(), body.size());
  crypto_auth_hmacsha256_final(&st, out);
}

// 12-byte IETF nonce: the 64-bit packet number (LE), then 0x01 (server → client) and zeros.
// Keys are per session and packet numbers never repeat, so no nonce is used twice.
std::array<uint8_t, crypto_aead_chacha20poly1305_ietf_NPUBBYTES> aead_nonce(uint64_t n) {
  std::array<uint8_t, crypto_aead_chacha20poly1305_ietf_NPUBBYTES> b{};
  for (int i = 0; i < 8; ++i) b[i] = static_cast<uint8_t>(n >> (8 * i));
  b[8] = 1;
  return b;
}

}  // namespace

void crypto_init() {
  static std::once_flag once;
  std::call_once(once, [] {
    // sodium_init fails only when the system has no entropy source: nothing can be secure.
    if (sodium_init() < 0) std::abort();
  });
}

Secret random_secret() {
  Secret s;
  random_bytes(s);
  return s;
}

void random_bytes(std::span<uint8_t> out) {
  crypto_init();
  randombytes_buf(out.data(), out.size());
}

std::array<uint8_t, kTokenBytes> TokenAuthority::issue(const TokenContents& contents) const {
  crypto_init();
  std::vector<uint8_t> body;
  body.reserve(kTokenBytes);
  ByteWriter w(body);
  uint8_t nonce[kNonceBytes];
  randombytes_buf(nonce, sizeof nonce);
  w.bytes(nonce);
  w.u32(contents.session_id);
  w.u64(contents.expiry_unix_ms);
  w.bytes(contents.client_ip);
  std::array<uint8_t, kTokenBytes> token{};
  std::memcpy(token.data(), body.data(), kTokenBodyBytes);
  token_hmac(secret_, std::span(token).first(kTokenBodyBytes), token.data() + kTokenBodyBytes);
  return token;
}

Expected<TokenContents> TokenAuthority::verify(std::span<const uint8_t> token,
                                               const IpAddress& from, uint64_t now_unix_ms) const {
  crypto_init();
  if (token.size() != kTokenBytes) return Drop::BadToken;
  uint8_t expect[crypto_auth_hmacsha256_BYTES];
  token_hmac(secret_, token.first(kTokenBodyBytes), expect);
  if (sodium_memcmp(expect, token.data() + kTokenBodyBytes, sizeof expect) != 0) {
    return Drop::BadToken;
  }
  ByteReader r(token.subspan(kNonceBytes, kTokenBodyBytes - kNonceBytes));
  TokenContents c;
  c.session_id = r.u32();
  c.expiry_unix_ms = r.u64();
  r.bytes(c.client_ip);
  if (now_unix_ms > c.expiry_unix_ms) return Drop::ExpiredToken;
  if (sodium_memcmp(c.client_ip.data(), from.data(), from.size()) != 0) return Drop::WrongAddress;
  return c;
}

SessionKey TokenAuthority::session_key(std::span<const uint8_t, kTokenBytes> token) const {
  crypto_init();
  SessionKey key{};
  crypto_generichash_state st;
  crypto_generichash_init(&st, secret_.data(), secret_.size(), key.size());
  crypto_generichash_update(&st, reinterpret_cast<const unsigned char*>(kSessionDomain),
                            sizeof(kSessionDomain) - 1);
  crypto_generichash_update(&st, token.data(), token.size());
  crypto_generichash_final(&st, key.data(), key.size());
  return key;
}

Mac packet_mac(const SessionKey& key, std::span<const uint8_t> data) {
  crypto_init();
  Mac mac{};
  crypto_generichash(mac.data(), mac.size(), data.data(), data.size(), key.data(), key.size());
  return mac;
}

bool mac_equal(const Mac& a, std::span<const uint8_t> b) {
  crypto_init();
  return b.size() == a.size() && sodium_memcmp(a.data(), b.data(), a.size()) == 0;
}

std::vector<uint8_t> aead_seal(const SessionKey& key, uint64_t nonce, std::span<const uint8_t> ad,
                               std::span<const uint8_t> plain) {
  crypto_init();
  std::vector<uint8_t> out(plain.size() + kAeadTagBytes);
  const auto n = aead_nonce(nonce);
  unsigned long long len = 0;
  crypto_aead_chacha20poly1305_ietf_encrypt(out.data(), &len, plain.data(), plain.size(), ad.data(),
                                            ad.size(), nullptr, n.data(), key.data());
  out.resize(static_cast<size_t>(len));
  return out;
}

Expected<std::vector<uint8_t>> aead_open(const SessionKey& key, uint64_t nonce,
                                         std::span<const uint8_t> ad,
                                         std::span<const uint8_t> sealed) {
  crypto_init();
  if (sealed.size() < kAeadTagBytes) return Drop::Truncated;
  std::vector<uint8_t> out(sealed.size() - kAeadTagBytes);
  const auto n = aead_nonce(nonce);
  unsigned long long len = 0;
  if (crypto_aead_chacha20poly1305_ietf_decrypt(out.data(), &len, nullptr, sealed.data(),
                                                sealed.size(), ad.data(), ad.size(), n.data(),
                                                key.data()) != 0) {
    return Drop::BadMac;
  }
  out.resize(static_cast<size_t>(len));
  return out;
}

IpAddress ipv4_mapped(uint32_t host_order_ipv4) {
  IpAddress a{};
  a[10] = 0xFF;
  a[11] = 0xFF;
  for (int i = 0; i < 4; ++i) a[12 + i] = static_cast<uint8_t>(host_order_ipv4 >> (24 - 8 * i));
  return a;
}

}  // namespace throng::protocol
