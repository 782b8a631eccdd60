#include "throng/record/recording.hpp"

#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <type_traits>
#include <variant>

#include "throng/protocol/bytes.hpp"
#include "throng/protocol/control.hpp"

namespace throng::record {

namespace {

using protocol::ByteReader;
using protocol::ByteWriter;
using sim::ErrorCode;
using sim::Status;

constexpr std::array<char, 8> kMagic{'T', 'H', 'R', 'O', 'N', 'G', 'R', 'C'};
constexpr uint8_t kTickRecord = 1;
constexpr uint8_t kEndRecord = 2;
// Bounds a reader trusts before allocating: far above any real session, far below memory.
constexpr uint32_t kMaxTickBytes = 64u << 20;
constexpr uint32_t kMaxSceneBytes = 64u << 20;
constexpr size_t kMaxString = 4096;
constexpr size_t kMaxTracks = 4096;
// A tick holds at most this many tracks over all cameras: repeated sets are copies, so a
// small hostile file could otherwise expand into gigabytes.
constexpr size_t kMaxTracksPerTick = 64 * 1024;

enum class CommandKind : uint8_t { Joined = 1, Left = 2, Input = 3, Operator = 4 };

template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <class... F>
Overloaded(F...) -> Overloaded<F...>;

// CRC-32 (IEEE 802.3, reflected) of a tick body, written after it: a flipped bit in a track's
// position or a command's value decodes to a well-formed but different record, and a recording
// is evidence ("the replay equals the session"), so damage must be an error, never other inputs.
// It detects every error burst up to 32 bits. Bitwise: tick bodies are small.
uint32_t crc32(std::span<const uint8_t> bytes) {
  uint32_t crc = 0xffffffffu;
  for (const uint8_t b : bytes) {
    crc ^= b;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

void f64(ByteWriter& w, double v) {
  w.u64(std::bit_cast<uint64_t>(v));
}
double f64(ByteReader& r) {
  return std::bit_cast<double>(r.u64());
}

void write_command(ByteWriter& w, const net::Command& command) {
  std::visit(Overloaded{
                 [&](const net::PlayerJoined& c) {
                   w.u8(static_cast<uint8_t>(CommandKind::Joined));
                   w.u32(c.session);
                   w.str(c.name.substr(0, kMaxString));
                 },
                 [&](const net::PlayerLeft& c) {
                   w.u8(static_cast<uint8_t>(CommandKind::Left));
                   w.u32(c.session);
                 },
                 [&](const net::PlayerInput& c) {
                   w.u8(static_cast<uint8_t>(CommandKind::Input));
                   w.u32(c.session);
                   w.i16(c.input.move_x);
                   w.i16(c.input.move_y);
                   w.u8(c.input.buttons);
                 },
                 [&](const net::OperatorRequest& c) {
                   // The operator command in its wire form (SPEC.md §3.6): one codec, one spec.
                   w.u8(static_cast<uint8_t>(CommandKind::Operator));
                   w.u32(c.session);
                   const std::vector<uint8_t> frame = protocol::encode_frame(c.command);
                   w.u32(static_cast<uint32_t>(frame.size()));
                   w.bytes(frame);
                 },
                 [&](const auto&) {},  // not an input of the tick (track sets come as tracks)
             },
             command);
}

std::optional<net::Command> read_command(ByteReader& r, std::string& error) {
  const auto kind = static_cast<CommandKind>(r.u8());
  const uint32_t session = r.u32();
  switch (kind) {
    case CommandKind::Joined: {
      net::PlayerJoined c{session, r.str(kMaxString)};
      return c;
    }
    case CommandKind::Left:
      return net::PlayerLeft{session};
    case CommandKind::Input: {
      net::PlayerInput c;
      c.session = session;
      c.input.move_x = r.i16();
      c.input.move_y = r.i16();
      c.input.buttons = r.u8();
      return c;
    }
    case CommandKind::Operator: {
      const uint32_t n = r.u32();
      if (n < 5 || n > protocol::kMaxFrameBytes || n > r.remaining()) {
        error = "operator command of " + std::to_string(n) + " bytes";
        return std::nullopt;
      }
      std::vector<uint8_t> frame(n);
      r.bytes(frame);
      // Skip the u32 length prefix: decode_message takes the type byte and the body.
      auto message = protocol::decode_message(std::span<const uint8_t>(frame).subspan(4));
      const auto* op = message ? std::get_if<protocol::OperatorCommand>(&*message) : nullptr;
      if (!op) {
        error = "operator command that does not decode";
        return std::nullopt;
      }
      return net::OperatorRequest{session, *op};
    }
  }
  error = "unknown command kind " + std::to_string(static_cast<int>(kind));
  return std::nullopt;
}

}  // namespace

std::vector<uint8_t> encode_tick(const TickRecord& record,
                                 std::map<std::string, uint32_t, std::less<>>& last_sequence) {
  std::vector<uint8_t> out;
  ByteWriter w(out);
  w.u64(record.tick);
  size_t commands = 0;
  for (const net::Command& c : record.inputs.commands) {
    commands += std::holds_alternative<net::TracksReceived>(c) ? 0 : 1;
  }
  w.u16(static_cast<uint16_t>(std::min<size_t>(commands, UINT16_MAX)));
  w.u16(static_cast<uint16_t>(std::min<size_t>(record.inputs.tracks.cameras.size(), UINT16_MAX)));
  size_t written = 0;
  for (const net::Command& c : record.inputs.commands) {
    if (std::holds_alternative<net::TracksReceived>(c) || written == UINT16_MAX) continue;
    write_command(w, c);
    ++written;
  }
  size_t cameras = 0;
  for (const fusion::TrackSet& set : record.inputs.tracks.cameras) {
    if (cameras++ == UINT16_MAX) break;
    w.str(set.camera.substr(0, kMaxString));
    w.u32(set.sequence);
    f64(w, set.age_s);
    const auto it = last_sequence.find(set.camera);
    const bool fresh = it == last_sequence.end() || it->second != set.sequence;
    w.u8(fresh ? 1 : 0);
    if (!fresh) continue;
    last_sequence[set.camera] = set.sequence;
    const size_t n = std::min(set.tracks.size(), kMaxTracks);
    w.u16(static_cast<uint16_t>(n));
    for (size_t k = 0; k < n; ++k) {
      const fusion::TrackObs& t = set.tracks[k];
      w.u32(t.id);
      w.u8(static_cast<uint8_t>(t.state));
      w.f32(t.x);
      w.f32(t.y);
      w.f32(t.vx);
      w.f32(t.vy);
    }
  }
  w.u64(record.state_hash);
  return out;
}

sim::Result<TickRecord> decode_tick(
    std::span<const uint8_t> body,
    std::map<std::string, fusion::TrackSet, std::less<>>& last_sets) {
  ByteReader r(body);
  TickRecord rec;
  rec.tick = r.u64();
  const uint16_t commands = r.u16();
  const uint16_t cameras = r.u16();
  std::string error;
  for (uint16_t k = 0; k < commands && !r.failed(); ++k) {
    auto c = read_command(r, error);
    if (!c)
      return Status::error(ErrorCode::InvalidArgument,
                           "tick " + std::to_string(rec.tick) + ": " + error);
    rec.inputs.commands.push_back(std::move(*c));
  }
  size_t tracks_in_tick = 0;
  for (uint16_t k = 0; k < cameras && !r.failed(); ++k) {
    fusion::TrackSet set;
    set.camera = r.str(kMaxString);
    for (const fusion::TrackSet& earlier : rec.inputs.tracks.cameras) {
      if (earlier.camera == set.camera) {
        return Status::error(
            ErrorCode::InvalidArgument,
            "tick " + std::to_string(rec.tick) + ": camera " + set.camera + " appears twice");
      }
    }
    set.sequence = r.u32();
    set.age_s = f64(r);
    const uint8_t fresh = r.u8();
    if (fresh == 1) {
      const uint16_t n = r.u16();
      if (n > kMaxTracks) {
        return Status::error(
            ErrorCode::InvalidArgument,
            "tick " + std::to_string(rec.tick) + ": " + std::to_string(n) + " tracks in one set");
      }
      for (uint16_t t = 0; t < n && !r.failed(); ++t) {
        fusion::TrackObs o;
        o.id = r.u32();
        const uint8_t state = r.u8();
        if (state > 2) return Status::error(ErrorCode::InvalidArgument, "bad track state");
        o.state = static_cast<fusion::TrackState>(state);
        o.x = r.f32();
        o.y = r.f32();
        o.vx = r.f32();
        o.vy = r.f32();
        set.tracks.push_back(o);
      }
      last_sets[set.camera] = set;
    } else {
      const auto it = last_sets.find(set.camera);
      if (fresh != 0 || it == last_sets.end() || it->second.sequence != set.sequence) {
        return Status::error(ErrorCode::InvalidArgument,
                             "tick " + std::to_string(rec.tick) + ": camera " + set.camera +
                                 " repeats a track set the recording never held");
      }
      set.tracks = it->second.tracks;
    }
    tracks_in_tick += set.tracks.size();
    if (tracks_in_tick > kMaxTracksPerTick) {
      return Status::error(ErrorCode::InvalidArgument,
                           "tick " + std::to_string(rec.tick) + ": too many tracks");
    }
    rec.inputs.tracks.cameras.push_back(std::move(set));
  }
  rec.state_hash = r.u64();
  if (r.failed() || r.remaining() != 0) {
    return Status::error(ErrorCode::InvalidArgument,
                         "tick " + std::to_string(rec.tick) + ": malformed record");
  }
  return rec;
}

// ---- Recorder -----------------------------------------------------------------------------

sim::Result<std::unique_ptr<Recorder>> Recorder::create(const std::string& path,
                                                        const std::string& scene_source,
                                                        const std::string& scene_json) {
  std::unique_ptr<Recorder> rec(new Recorder());
  rec->path_ = path;
  rec->out_.open(path, std::ios::binary | std::ios::trunc);
  if (!rec->out_) {
    return Status::error(ErrorCode::NotFound,
                         "cannot create recording " + path + ": " + std::strerror(errno));
  }
  std::vector<uint8_t> header(kMagic.begin(), kMagic.end());
  ByteWriter w(header);
  w.u16(kRecordingVersion);
  w.u16(0);
  w.str(scene_source.substr(0, kMaxString));
  w.u32(static_cast<uint32_t>(scene_json.size()));
  w.bytes({reinterpret_cast<const uint8_t*>(scene_json.data()), scene_json.size()});
  if (Status s = rec->put(header); !s.ok()) return s;
  return rec;
}

Recorder::~Recorder() {
  if (!finished_ && !failed_) (void)finish(last_hash_);
}

Status Recorder::put(const std::vector<uint8_t>& bytes) {
  out_.write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
  if (!out_) {
    failed_ = true;
    return Status::error(ErrorCode::InvalidArgument, "recording " + path_ + ": write failed");
  }
  bytes_ += bytes.size();
  return Status::success();
}

Status Recorder::write(const TickRecord& record) {
  if (failed_ || finished_) return Status::success();
  const std::vector<uint8_t> body = encode_tick(record, last_sequence_);
  std::vector<uint8_t> framed;
  framed.reserve(body.size() + 9);
  ByteWriter w(framed);
  w.u8(kTickRecord);
  w.u32(static_cast<uint32_t>(body.size()));
  w.bytes(body);
  w.u32(crc32(body));
  ++ticks_;
  last_hash_ = record.state_hash;
  return put(framed);
}

Status Recorder::finish(uint64_t final_hash) {
  if (failed_ || finished_) return Status::success();
  finished_ = true;
  std::vector<uint8_t> end;
  ByteWriter w(end);
  w.u8(kEndRecord);
  w.u64(ticks_);
  w.u64(final_hash);
  if (Status s = put(end); !s.ok()) return s;
  out_.flush();
  if (!out_)
    return Status::error(ErrorCode::InvalidArgument, "recording " + path_ + ": flush failed");
  return Status::success();
}

// ---- Player -------------------------------------------------------------------------------

namespace {

bool read_exact(std::ifstream& in, void* out, size_t n) {
  in.read(static_cast<char*>(out), static_cast<std::streamsize>(n));
  return static_cast<size_t>(in.gcount()) == n;
}

template <class T>
bool read_le(std::ifstream& in, T& v) {
  std::array<uint8_t, sizeof(T)> b{};
  if (!read_exact(in, b.data(), b.size())) return false;
  ByteReader r(b);
  if constexpr (sizeof(T) == 1) v = r.u8();
  if constexpr (sizeof(T) == 2) v = r.u16();
  if constexpr (sizeof(T) == 4) v = r.u32();
  if constexpr (sizeof(T) == 8) v = r.u64();
  return true;
}

}  // namespace

sim::Result<std::unique_ptr<Player>> Player::open(const std::string& path) {
  std::unique_ptr<Player> p(new Player());
  p->path_ = path;
  p->in_.open(path, std::ios::binary);
  const auto bad = [&](const std::string& what) {
    return Status::error(ErrorCode::InvalidArgument, "recording " + path + ": " + what);
  };
  if (!p->in_) {
    return Status::error(ErrorCode::NotFound,
                         "cannot open recording " + path + ": " + std::strerror(errno));
  }
  std::array<char, 8> magic{};
  if (!read_exact(p->in_, magic.data(), magic.size()) || magic != kMagic) {
    return bad("not a Throng recording (no THRONGRC header)");
  }
  uint16_t version = 0, reserved = 0, source_len = 0;
  if (!read_le(p->in_, version) || !read_le(p->in_, reserved)) return bad("truncated header");
  if (version != kRecordingVersion) {
    return bad("format version " + std::to_string(version) + "; this build reads version " +
               std::to_string(kRecordingVersion));
  }
  if (!read_le(p->in_, source_len) || source_len > kMaxString) return bad("truncated header");
  p->scene_source_.resize(source_len);
  if (!read_exact(p->in_, p->scene_source_.data(), source_len)) return bad("truncated header");
  uint32_t scene_len = 0;
  if (!read_le(p->in_, scene_len) || scene_len > kMaxSceneBytes) return bad("truncated header");
  p->scene_json_.resize(scene_len);
  if (!read_exact(p->in_, p->scene_json_.data(), scene_len)) return bad("truncated scene");
  return p;
}

std::optional<TickRecord> Player::fail(std::string what) {
  error_ = "recording " + path_ + ": " + std::move(what);
  return std::nullopt;
}

std::optional<TickRecord> Player::next() {
  if (ended_ || !error_.empty()) return std::nullopt;
  const std::streamoff at = in_.tellg();
  uint8_t kind = 0;
  if (!read_le(in_, kind)) return fail("ends without an end record (cut off?)");
  if (kind == kEndRecord) {
    if (!read_le(in_, end_ticks_) || !read_le(in_, end_hash_)) return fail("truncated end record");
    // A damaged kind byte can turn a tick into a false end: the count tells them apart.
    if (end_ticks_ != ticks_read_) {
      return fail("the end record counts " + std::to_string(end_ticks_) +
                  " ticks, the file holds " + std::to_string(ticks_read_) + " (damaged)");
    }
    ended_ = true;
    return std::nullopt;
  }
  if (kind != kTickRecord) return fail("unknown record kind " + std::to_string(kind));
  uint32_t n = 0;
  if (!read_le(in_, n) || n > kMaxTickBytes) return fail("truncated or oversized tick record");
  std::vector<uint8_t> body(n);
  uint32_t crc = 0;
  if (!read_exact(in_, body.data(), n) || !read_le(in_, crc)) return fail("truncated tick record");
  if (crc != crc32(body)) {
    return fail("the tick record at byte " + std::to_string(at) +
                " is damaged (checksum mismatch)");
  }
  ++ticks_read_;
  auto rec = decode_tick(body, last_sets_);
  if (!rec) return fail(rec.error().message);
  return std::move(*rec);
}

}  // namespace throng::record
