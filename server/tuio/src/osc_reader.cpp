#include "throng/tuio/osc_reader.hpp"

#include <bit>
#include <cstring>

namespace throng::tuio {

const char* osc_error_name(OscError e) {
  switch (e) {
    case OscError::None:
      return "none";
    case OscError::Size:
      return "size";
    case OscError::String:
      return "string";
    case OscError::Address:
      return "address";
    case OscError::TypeTags:
      return "type_tags";
    case OscError::Argument:
      return "argument";
    case OscError::Bundle:
      return "bundle";
    case OscError::Depth:
      return "depth";
    case OscError::TooMany:
      return "too_many";
  }
  return "unknown";
}

namespace {

uint32_t be32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}

uint64_t be64(const uint8_t* p) {
  return (uint64_t{be32(p)} << 32) | be32(p + 4);
}

// A cursor over one element's bytes; every read says whether it fitted.
class Cursor {
public:
  explicit Cursor(std::span<const uint8_t> bytes) : bytes_(bytes) {}
  [[nodiscard]] size_t left() const { return bytes_.size() - at_; }
  [[nodiscard]] bool done() const { return at_ == bytes_.size(); }

  bool u32(uint32_t& v) {
    if (left() < 4) return false;
    v = be32(bytes_.data() + at_);
    at_ += 4;
    return true;
  }
  bool u64(uint64_t& v) {
    if (left() < 8) return false;
    v = be64(bytes_.data() + at_);
    at_ += 8;
    return true;
  }
  // An OSC-string: characters up to a NUL, then NULs up to the next multiple of 4.
  OscError string(std::string_view& s) {
    const uint8_t* start = bytes_.data() + at_;
    const void* nul = std::memchr(start, 0, left());
    if (nul == nullptr) return OscError::String;
    const auto length = static_cast<size_t>(static_cast<const uint8_t*>(nul) - start);
    const size_t padded = (length + 4) & ~size_t{3};
    if (padded > left()) return OscError::String;
    for (size_t k = length; k < padded; ++k) {
      if (start[k] != 0) return OscError::String;
    }
    s = std::string_view(reinterpret_cast<const char*>(start), length);
    at_ += padded;
    return OscError::None;
  }
  bool blob(std::span<const uint8_t>& b) {
    uint32_t size = 0;
    if (!u32(size) || size > left()) return false;
    const size_t padded = (size_t{size} + 3) & ~size_t{3};
    if (padded > left()) return false;
    b = bytes_.subspan(at_, size);
    at_ += padded;
    return true;
  }
  std::span<const uint8_t> take(size_t n) {
    const auto s = bytes_.subspan(at_, n);
    at_ += n;
    return s;
  }

private:
  std::span<const uint8_t> bytes_;
  size_t at_ = 0;
};

OscError read_message(std::span<const uint8_t> bytes, OscPacket& out) {
  if (out.messages.size() >= kMaxMessages) return OscError::TooMany;
  Cursor c(bytes);
  OscMessageView m;
  if (const OscError e = c.string(m.address); e != OscError::None) return e;
  if (m.address.empty() || m.address.front() != '/') return OscError::Address;
  std::string_view tags;
  if (c.done()) return OscError::TypeTags;
  if (const OscError e = c.string(tags); e != OscError::None) return e;
  if (tags.empty() || tags.front() != ',') return OscError::TypeTags;
  m.types = tags.substr(1);
  m.first_arg = out.args.size();
  for (const char type : m.types) {
    OscArg a;
    a.type = type;
    uint32_t u = 0;
    switch (type) {
      case 'i':
      case 'c':
      case 'r':
      case 'm':
        if (!c.u32(u)) return OscError::Argument;
        a.i = static_cast<int32_t>(u);
        break;
      case 'f':
        if (!c.u32(u)) return OscError::Argument;
        a.f = std::bit_cast<float>(u);
        break;
      case 't':
      case 'h':
      case 'd':
        if (!c.u64(a.t)) return OscError::Argument;
        break;
      case 's':
      case 'S':
        if (const OscError e = c.string(a.s); e != OscError::None) {
          return e == OscError::String ? OscError::Argument : e;
        }
        break;
      case 'b':
        if (!c.blob(a.blob)) return OscError::Argument;
        break;
      case 'T':
      case 'F':
      case 'N':
      case 'I':
        break;  // no bytes
      default:
        return OscError::TypeTags;
    }
    out.args.push_back(a);
  }
  if (!c.done()) return OscError::Argument;
  out.messages.push_back(m);
  return OscError::None;
}

constexpr uint8_t kBundleTag[8] = {'#', 'b', 'u', 'n', 'd', 'l', 'e', 0};

bool is_bundle(std::span<const uint8_t> bytes) {
  return bytes.size() >= 8 && std::memcmp(bytes.data(), kBundleTag, 8) == 0;
}

OscError read_element(std::span<const uint8_t> bytes, size_t depth, OscPacket& out);

OscError read_bundle(std::span<const uint8_t> bytes, size_t depth, OscPacket& out) {
  if (depth >= kMaxBundleDepth) return OscError::Depth;
  if (bytes.size() < 16) return OscError::Bundle;
  Cursor c(bytes);
  (void)c.take(8);
  uint64_t time_tag = 0;
  (void)c.u64(time_tag);
  if (depth == 0) out.time_tag = time_tag;
  while (!c.done()) {
    uint32_t size = 0;
    if (!c.u32(size) || size == 0 || size % 4 != 0 || size > c.left()) return OscError::Bundle;
    if (const OscError e = read_element(c.take(size), depth + 1, out); e != OscError::None) {
      return e;
    }
  }
  return OscError::None;
}

OscError read_element(std::span<const uint8_t> bytes, size_t depth, OscPacket& out) {
  if (bytes.empty() || bytes.size() % 4 != 0) return OscError::Size;
  if (bytes[0] == '#') {
    if (!is_bundle(bytes)) return OscError::Bundle;
    return read_bundle(bytes, depth, out);
  }
  return read_message(bytes, out);
}

}  // namespace

OscError read_packet(std::span<const uint8_t> datagram, OscPacket& out) {
  out.bundle = false;
  out.time_tag = 0;
  out.messages.clear();
  out.args.clear();
  if (datagram.size() < 8 || datagram.size() % 4 != 0) return OscError::Size;
  out.bundle = is_bundle(datagram);
  const OscError e = read_element(datagram, 0, out);
  if (e != OscError::None) {
    out.messages.clear();
    out.args.clear();
  }
  return e;
}

}  // namespace throng::tuio
