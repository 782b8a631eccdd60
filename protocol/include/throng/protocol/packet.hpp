#pragma once
// UDP datagrams (SPEC.md §4). Every datagram starts with u8 type, u32 session id, u64 packet
// number (per sender and session, starting at 1, never reused). Client → server datagrams end
// with a 16-byte MAC under the session key over everything before it; the server checks, in
// order: size, type, session known, MAC, replay window, then the body. Server → client
// snapshot datagrams are either plain or AEAD-sealed (Welcome.encrypted).

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "throng/protocol/control.hpp"
#include "throng/protocol/crypto.hpp"
#include "throng/protocol/expected.hpp"

namespace throng::protocol {

enum class PacketType : uint8_t {
  ConnectRequest = 1,     // c→s: token; padded so the server's answer is never larger
  Challenge = 2,          // s→c: cookie the client must echo (proves its address)
  ChallengeResponse = 3,  // c→s: the cookie
  Snapshot = 4,           // s→c: one snapshot part
  ClientUpdate = 5,       // c→s: acks, input, viewport
  Disconnect = 6,         // either way
};

inline constexpr size_t kHeaderBytes = 13;           // type + session + packet number
inline constexpr size_t kConnectRequestBytes = 256;  // fixed size, padding included
inline constexpr size_t kCookieBytes = 16;
// Snapshot header: common header, u16 seq, u16 baseline seq, u64 newest client packet seen.
inline constexpr size_t kSnapshotHeaderBytes = kHeaderBytes + 2 + 2 + 8;
inline constexpr uint16_t kNoBaselineSeq = 0xFFFF;  // with baseline_tick = kNoTick in the part

struct PacketHeader {
  PacketType type = PacketType::ClientUpdate;
  uint32_t session_id = 0;
  uint64_t packet = 0;
};

// Reads the common header without authenticating anything (to find the session key).
Expected<PacketHeader> read_header(std::span<const uint8_t> datagram);
// Verifies the trailing MAC of a client → server datagram.
bool verify_mac(const SessionKey& key, std::span<const uint8_t> datagram);

using Cookie = std::array<uint8_t, kCookieBytes>;

struct ClientInput {
  int16_t move_x = 0, move_y = 0;  // desired direction × 32767 (length ≤ 1: speed fraction)
  uint8_t buttons = 0;
};
struct Viewport {
  float min_x = 0, min_y = 0, max_x = 0, max_y = 0;  // m, world coordinates
};
struct ClientUpdate {
  bool has_ack = false;
  uint16_t ack = 0;        // newest complete snapshot seq
  uint32_t ack_bits = 0;   // the 32 before it
  std::optional<ClientInput> input;
  std::optional<Viewport> viewport;
};

// ---- client → server (MAC appended) ----
std::vector<uint8_t> write_connect_request(const SessionKey& key, uint32_t session, uint64_t packet,
                                           std::span<const uint8_t, kTokenBytes> token);
std::vector<uint8_t> write_challenge_response(const SessionKey& key, uint32_t session,
                                              uint64_t packet, const Cookie& cookie);
std::vector<uint8_t> write_client_update(const SessionKey& key, uint32_t session, uint64_t packet,
                                         const ClientUpdate& update);
std::vector<uint8_t> write_client_disconnect(const SessionKey& key, uint32_t session,
                                             uint64_t packet);

// Bodies of client → server datagrams whose header and MAC were already checked.
Expected<std::array<uint8_t, kTokenBytes>> read_connect_request(std::span<const uint8_t> datagram);
Expected<Cookie> read_challenge_response(std::span<const uint8_t> datagram);
Expected<ClientUpdate> read_client_update(std::span<const uint8_t> datagram);

// ---- server → client ----
// Challenge and Disconnect carry a MAC too (the client checks them).
std::vector<uint8_t> write_challenge(const SessionKey& key, uint32_t session, uint64_t packet,
                                     const Cookie& cookie);
Expected<Cookie> read_challenge(const SessionKey& key, std::span<const uint8_t> datagram);
std::vector<uint8_t> write_server_disconnect(const SessionKey& key, uint32_t session,
                                             uint64_t packet);

struct SnapshotPacketHeader {
  uint32_t session_id = 0;
  uint64_t packet = 0;
  uint16_t seq = 0;
  uint16_t baseline_seq = kNoBaselineSeq;
  uint64_t ack_packet = 0;  // newest client packet number the server has accepted
};
// The per-client header; the shared part bytes follow it unchanged (plain mode), so a server
// can send one encoded part to many clients with a scatter/gather write.
std::array<uint8_t, kSnapshotHeaderBytes> write_snapshot_header(const SnapshotPacketHeader& h);
// Sealed mode: header || AEAD(part) with the header as associated data.
std::vector<uint8_t> write_sealed_snapshot(const SessionKey& key, const SnapshotPacketHeader& h,
                                           std::span<const uint8_t> part);

struct SnapshotPacket {
  SnapshotPacketHeader header;
  std::vector<uint8_t> part;  // the snapshot part (see snapshot.hpp), opened if sealed
};
Expected<SnapshotPacket> read_snapshot_packet(std::span<const uint8_t> datagram,
                                              const SessionKey& key, bool sealed);

}  // namespace throng::protocol
