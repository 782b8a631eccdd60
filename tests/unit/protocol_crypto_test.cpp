// Connect tokens, session keys, MACs and AEAD: what is accepted, and that every kind of
// tampering is refused with its own reason.

#include <gtest/gtest.h>

#include <set>

#include "throng/protocol/crypto.hpp"

namespace throng::protocol {
namespace {

const IpAddress kClient = ipv4_mapped(0x7F000001);  // 127.0.0.1
constexpr uint64_t kNow = 1'800'000'000'000ull;

TEST(Crypto, Ipv4MappedLayout) {
  const IpAddress a = ipv4_mapped(0xC0A80102);  // 192.168.1.2
  for (int i = 0; i < 10; ++i) EXPECT_EQ(a[i], 0);
  EXPECT_EQ(a[10], 0xFF);
  EXPECT_EQ(a[11], 0xFF);
  EXPECT_EQ(a[12], 192);
  EXPECT_EQ(a[15], 2);
}

TEST(Crypto, TokenVerifiesAndReturnsItsContents) {
  const TokenAuthority auth(random_secret());
  const auto token = auth.issue({1234, kNow + 10'000, kClient});
  auto c = auth.verify(token, kClient, kNow);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->session_id, 1234u);
  EXPECT_EQ(c->expiry_unix_ms, kNow + 10'000);
  EXPECT_EQ(c->client_ip, kClient);
  EXPECT_TRUE(auth.verify(token, kClient, kNow + 10'000).has_value());  // expiry inclusive
}

TEST(Crypto, AnyChangedByteIsAForgery) {
  const TokenAuthority auth(random_secret());
  const auto token = auth.issue({1, kNow + 1000, kClient});
  for (size_t i = 0; i < token.size(); ++i) {
    auto bad = token;
    bad[i] ^= 0x80;
    auto r = auth.verify(bad, kClient, kNow);
    ASSERT_FALSE(r.has_value()) << i;
    EXPECT_EQ(r.error(), Drop::BadToken);
  }
  EXPECT_EQ(auth.verify(std::span(token).first(75), kClient, kNow).error(), Drop::BadToken);
  const TokenAuthority other(random_secret());
  EXPECT_EQ(other.verify(token, kClient, kNow).error(), Drop::BadToken);
}

TEST(Crypto, ExpiredAndWrongAddressAreTheirOwnReasons) {
  const TokenAuthority auth(random_secret());
  const auto token = auth.issue({1, kNow, kClient});
  EXPECT_EQ(auth.verify(token, kClient, kNow + 1).error(), Drop::ExpiredToken);
  EXPECT_EQ(auth.verify(token, ipv4_mapped(0x7F000002), kNow).error(), Drop::WrongAddress);
  // The MAC is checked first: a forged, expired token is a forgery.
  auto forged = token;
  forged[20] ^= 1;
  EXPECT_EQ(auth.verify(forged, kClient, kNow + 1).error(), Drop::BadToken);
}

TEST(Crypto, SessionKeysAreDeterministicPerTokenAndDistinctAcrossTokens) {
  const Secret secret = random_secret();
  const TokenAuthority auth(secret);
  const TokenAuthority same(secret);
  std::set<SessionKey> keys;
  for (int i = 0; i < 50; ++i) {
    const auto token = auth.issue({7, kNow, kClient});  // same contents each time
    EXPECT_EQ(auth.session_key(token), same.session_key(token));
    keys.insert(auth.session_key(token));
  }
  EXPECT_EQ(keys.size(), 50u);
  const auto token = auth.issue({7, kNow, kClient});
  EXPECT_NE(auth.session_key(token), TokenAuthority(random_secret()).session_key(token));
}

TEST(Crypto, MacDependsOnKeyAndData) {
  SessionKey k{};
  k[0] = 1;
  const std::vector<uint8_t> data = {1, 2, 3};
  const Mac m = packet_mac(k, data);
  EXPECT_TRUE(mac_equal(m, m));
  EXPECT_EQ(packet_mac(k, data), m);
  SessionKey k2 = k;
  k2[31] = 1;
  EXPECT_FALSE(mac_equal(packet_mac(k2, data), m));
  const std::vector<uint8_t> data2 = {1, 2, 4};
  EXPECT_FALSE(mac_equal(packet_mac(k, data2), m));
  EXPECT_FALSE(mac_equal(m, std::span(m).first(15)));
}

TEST(Crypto, AeadOpensOnlyWithTheSameKeyNonceAndHeader) {
  SessionKey k{};
  k[5] = 9;
  const std::vector<uint8_t> ad = {0xAA, 0xBB};
  const std::vector<uint8_t> plain = {10, 20, 30, 40};
  const auto sealed = aead_seal(k, 77, ad, plain);
  EXPECT_EQ(sealed.size(), plain.size() + kAeadTagBytes);
  EXPECT_NE(std::vector<uint8_t>(sealed.begin(), sealed.begin() + 4), plain);
  auto opened = aead_open(k, 77, ad, sealed);
  ASSERT_TRUE(opened.has_value());
  EXPECT_EQ(*opened, plain);
  EXPECT_EQ(aead_open(k, 78, ad, sealed).error(), Drop::BadMac);
  const std::vector<uint8_t> ad2 = {0xAA, 0xBC};
  EXPECT_EQ(aead_open(k, 77, ad2, sealed).error(), Drop::BadMac);
  EXPECT_EQ(aead_open(k, 77, ad, std::span(sealed).first(15)).error(), Drop::Truncated);
  auto empty = aead_seal(k, 1, ad, {});
  EXPECT_TRUE(aead_open(k, 1, ad, empty).has_value());
}

}  // namespace
}  // namespace throng::protocol
