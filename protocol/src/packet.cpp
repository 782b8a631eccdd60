// UDP datagrams (SPEC.md §4): u8 type | u32 session | u64 packet number | body [| MAC].

#include "throng/protocol/packet.hpp"

#include <algorithm>
#include <cmath>

#include "throng/protocol/bytes.hpp"
#include "throng/protocol/version.hpp"

namespace throng::protocol {

namespace {

constexpr uint8_t kUpdateHasAck = 1u << 0;
constexpr uint8_t kUpdateHasInput = 1u << 1;
constexpr uint8_t kUpdateHasViewport = 1u << 2;
constexpr size_t kChallengeBytes = kHeaderBytes + kCookieBytes + kMacBytes;  // 45
constexpr size_t kConnectPadding = kConnectRequestBytes - kHeaderBytes - kTokenBytes - kMacBytes;

void put_header(ByteWriter& w, PacketType type, uint32_t session, uint64_t packet) {
  w.u8(static_cast<uint8_t>(type));
  w.u32(session);
  w.u64(packet);
}

std::vector<uint8_t> start(PacketType type, uint32_t session, uint64_t packet) {
  std::vector<uint8_t> out;
  out.reserve(64);
  ByteWriter w(out);
  put_header(w, type, session, packet);
  return out;
}

std::vector<uint8_t> seal_mac(const SessionKey& key, std::vector<uint8_t> out) {
  const Mac mac = packet_mac(key, out);
  out.insert(out.end(), mac.begin(), mac.end());
  return out;
}

// The body of a MAC'd datagram of the given type: between the header and the MAC.
Expected<std::span<const uint8_t>> body_of(std::span<const uint8_t> d, PacketType type) {
  auto h = read_header(d);
  if (!h) return h.error();
  if (h->type != type) return Drop::BadType;
  if (d.size() < kHeaderBytes + kMacBytes) return Drop::Truncated;
  return d.subspan(kHeaderBytes, d.size() - kHeaderBytes - kMacBytes);
}

bool finite(float v) {
  return std::isfinite(v);
}

}  // namespace

Expected<PacketHeader> read_header(std::span<const uint8_t> datagram) {
  if (datagram.size() > kMaxDatagramBytes) return Drop::Oversized;
  if (datagram.size() < kHeaderBytes) return Drop::Truncated;
  ByteReader r(datagram);
  const uint8_t type = r.u8();
  if (type < static_cast<uint8_t>(PacketType::ConnectRequest) ||
      type > static_cast<uint8_t>(PacketType::Disconnect)) {
    return Drop::BadType;
  }
  PacketHeader h;
  h.type = static_cast<PacketType>(type);
  h.session_id = r.u32();
  h.packet = r.u64();
  return h;
}

bool verify_mac(const SessionKey& key, std::span<const uint8_t> datagram) {
  if (datagram.size() < kHeaderBytes + kMacBytes) return false;
  const size_t n = datagram.size() - kMacBytes;
  return mac_equal(packet_mac(key, datagram.first(n)), datagram.subspan(n));
}

std::vector<uint8_t> write_connect_request(const SessionKey& key, uint32_t session, uint64_t packet,
                                           std::span<const uint8_t, kTokenBytes> token) {
  auto out = start(PacketType::ConnectRequest, session, packet);
  out.insert(out.end(), token.begin(), token.end());
  out.resize(out.size() + kConnectPadding, 0);
  return seal_mac(key, std::move(out));
}

std::vector<uint8_t> write_challenge_response(const SessionKey& key, uint32_t session,
                                              uint64_t packet, const Cookie& cookie) {
  auto out = start(PacketType::ChallengeResponse, session, packet);
  out.insert(out.end(), cookie.begin(), cookie.end());
  return seal_mac(key, std::move(out));
}

std::vector<uint8_t> write_client_update(const SessionKey& key, uint32_t session, uint64_t packet,
                                         const ClientUpdate& update) {
  auto out = start(PacketType::ClientUpdate, session, packet);
  ByteWriter w(out);
  uint8_t flags = 0;
  if (update.has_ack) flags |= kUpdateHasAck;
  if (update.input) flags |= kUpdateHasInput;
  if (update.viewport) flags |= kUpdateHasViewport;
  w.u8(flags);
  if (update.has_ack) {
    w.u16(update.ack);
    w.u32(update.ack_bits);
  }
  if (update.input) {
    w.i16(update.input->move_x);
    w.i16(update.input->move_y);
    w.u8(update.input->buttons);
  }
  if (update.viewport) {
    w.f32(update.viewport->min_x);
    w.f32(update.viewport->min_y);
    w.f32(update.viewport->max_x);
    w.f32(update.viewport->max_y);
  }
  return seal_mac(key, std::move(out));
}

std::vector<uint8_t> write_client_disconnect(const SessionKey& key, uint32_t session,
                                             uint64_t packet) {
  return seal_mac(key, start(PacketType::Disconnect, session, packet));
}

Expected<std::array<uint8_t, kTokenBytes>> read_connect_request(std::span<const uint8_t> datagram) {
  auto body = body_of(datagram, PacketType::ConnectRequest);
  if (!body) return body.error();
  // Fixed size, so the Challenge (45 bytes) is always smaller than what provoked it.
  if (datagram.size() < kConnectRequestBytes) return Drop::Truncated;
  if (datagram.size() > kConnectRequestBytes) return Drop::BadValue;
  std::array<uint8_t, kTokenBytes> token{};
  std::copy_n(body->begin(), kTokenBytes, token.begin());
  for (size_t i = kTokenBytes; i < body->size(); ++i) {
    if ((*body)[i] != 0) return Drop::BadValue;  // padding is zero
  }
  return token;
}

Expected<Cookie> read_challenge_response(std::span<const uint8_t> datagram) {
  auto body = body_of(datagram, PacketType::ChallengeResponse);
  if (!body) return body.error();
  if (body->size() < kCookieBytes) return Drop::Truncated;
  if (body->size() > kCookieBytes) return Drop::BadValue;
  Cookie c{};
  std::copy_n(body->begin(), kCookieBytes, c.begin());
  return c;
}

Expected<ClientUpdate> read_client_update(std::span<const uint8_t> datagram) {
  auto body = body_of(datagram, PacketType::ClientUpdate);
  if (!body) return body.error();
  ByteReader r(*body);
  ClientUpdate u;
  const uint8_t flags = r.u8();
  if (r.failed()) return Drop::Truncated;
  if ((flags & ~(kUpdateHasAck | kUpdateHasInput | kUpdateHasViewport)) != 0) {
    return Drop::BadValue;
  }
  if ((flags & kUpdateHasAck) != 0) {
    u.has_ack = true;
    u.ack = r.u16();
    u.ack_bits = r.u32();
  }
  if ((flags & kUpdateHasInput) != 0) {
    ClientInput in;
    in.move_x = r.i16();
    in.move_y = r.i16();
    in.buttons = r.u8();
    u.input = in;
  }
  if ((flags & kUpdateHasViewport) != 0) {
    Viewport v;
    v.min_x = r.f32();
    v.min_y = r.f32();
    v.max_x = r.f32();
    v.max_y = r.f32();
    u.viewport = v;
  }
  if (r.failed()) return Drop::Truncated;
  if (r.remaining() != 0) return Drop::BadValue;
  if (u.viewport) {
    const Viewport& v = *u.viewport;
    if (!finite(v.min_x) || !finite(v.min_y) || !finite(v.max_x) || !finite(v.max_y) ||
        v.min_x > v.max_x || v.min_y > v.max_y) {
      return Drop::BadValue;
    }
  }
  return u;
}

std::vector<uint8_t> write_challenge(const SessionKey& key, uint32_t session, uint64_t packet,
                                     const Cookie& cookie) {
  auto out = start(PacketType::Challenge, session, packet);
  out.insert(out.end(), cookie.begin(), cookie.end());
  return seal_mac(key, std::move(out));
}

Expected<Cookie> read_challenge(const SessionKey& key, std::span<const uint8_t> datagram) {
  auto body = body_of(datagram, PacketType::Challenge);
  if (!body) return body.error();
  if (datagram.size() < kChallengeBytes) return Drop::Truncated;
  if (datagram.size() > kChallengeBytes) return Drop::BadValue;
  if (!verify_mac(key, datagram)) return Drop::BadMac;
  Cookie c{};
  std::copy_n(body->begin(), kCookieBytes, c.begin());
  return c;
}

std::vector<uint8_t> write_server_disconnect(const SessionKey& key, uint32_t session,
                                             uint64_t packet) {
  return seal_mac(key, start(PacketType::Disconnect, session, packet));
}

std::array<uint8_t, kSnapshotHeaderBytes> write_snapshot_header(const SnapshotPacketHeader& h) {
  std::vector<uint8_t> v;
  v.reserve(kSnapshotHeaderBytes);
  ByteWriter w(v);
  put_header(w, PacketType::Snapshot, h.session_id, h.packet);
  w.u16(h.seq);
  w.u16(h.baseline_seq);
  w.u64(h.ack_packet);
  std::array<uint8_t, kSnapshotHeaderBytes> out{};
  std::copy_n(v.begin(), kSnapshotHeaderBytes, out.begin());
  return out;
}

std::vector<uint8_t> write_sealed_snapshot(const SessionKey& key, const SnapshotPacketHeader& h,
                                           std::span<const uint8_t> part) {
  const auto header = write_snapshot_header(h);
  std::vector<uint8_t> out(header.begin(), header.end());
  const auto sealed = aead_seal(key, h.packet, header, part);
  out.insert(out.end(), sealed.begin(), sealed.end());
  return out;
}

Expected<SnapshotPacket> read_snapshot_packet(std::span<const uint8_t> datagram,
                                              const SessionKey& key, bool sealed) {
  auto h = read_header(datagram);
  if (!h) return h.error();
  if (h->type != PacketType::Snapshot) return Drop::BadType;
  if (datagram.size() < kSnapshotHeaderBytes) return Drop::Truncated;
  ByteReader r(datagram.subspan(kHeaderBytes));
  SnapshotPacket p;
  p.header.session_id = h->session_id;
  p.header.packet = h->packet;
  p.header.seq = r.u16();
  p.header.baseline_seq = r.u16();
  p.header.ack_packet = r.u64();
  const auto body = r.rest();
  if (sealed) {
    auto opened = aead_open(key, h->packet, datagram.first(kSnapshotHeaderBytes), body);
    if (!opened) return opened.error();
    p.part = std::move(*opened);
  } else {
    p.part.assign(body.begin(), body.end());
  }
  if (p.part.empty()) return Drop::Truncated;
  return p;
}

}  // namespace throng::protocol
