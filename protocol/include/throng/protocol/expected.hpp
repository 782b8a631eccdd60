#pragma once
// Errors as values at the protocol boundary. Decoding untrusted bytes never throws and never
// asserts: a failed check returns the reason, and the caller counts it (see Drop).

#include <cstdint>
#include <string_view>
#include <utility>
#include <variant>

namespace throng::protocol {

// Why an incoming frame or datagram was ignored. Receivers keep one counter per reason; the
// names (drop_name) appear in the status line and in ServerStats.
enum class Drop : uint8_t {
  Truncated = 0,   // shorter than its fields say
  Oversized,       // longer than the protocol allows (datagram > 1200, frame > cap)
  BadType,         // unknown message or packet type
  BadValue,        // a field out of its range, trailing bytes, inconsistent counts
  BadVersion,      // protocol version mismatch
  BadMac,          // MAC or AEAD tag does not verify
  BadToken,        // connect token forged or damaged
  ExpiredToken,    // connect token past its expiry
  WrongAddress,    // token issued to another client address
  Replayed,        // sequence number already seen or older than the replay window
  UnknownSession,  // no such session (or not yet past the handshake)
  NoBaseline,      // delta against a baseline the receiver does not hold
  NotAllowed,      // role may not send this (a spectator's input, a player's command)
  NotVision,       // a TrackSet from a session that is not a vision process
  Count
};

inline constexpr size_t kDropCount = static_cast<size_t>(Drop::Count);

std::string_view drop_name(Drop reason);

// A value or the reason there is none. The subset of std::expected (C++23) this code needs.
template <class T>
class Expected {
public:
  Expected(T value) : v_(std::in_place_index<0>, std::move(value)) {}  // NOLINT: implicit
  Expected(Drop reason) : v_(std::in_place_index<1>, reason) {}        // NOLINT: implicit

  [[nodiscard]] bool has_value() const { return v_.index() == 0; }
  explicit operator bool() const { return has_value(); }
  T& operator*() & { return std::get<0>(v_); }
  const T& operator*() const& { return std::get<0>(v_); }
  T&& operator*() && { return std::get<0>(std::move(v_)); }
  T* operator->() { return &std::get<0>(v_); }
  const T* operator->() const { return &std::get<0>(v_); }
  [[nodiscard]] Drop error() const { return std::get<1>(v_); }

private:
  std::variant<T, Drop> v_;
};

}  // namespace throng::protocol
