#pragma once
// A strict OSC 1.0 reader for untrusted datagrams (TUIO input, input.hpp). Every read is
// bounds-checked; nothing asserts, throws or allocates beyond the caller's vectors; a packet
// that breaks a rule is rejected whole with the first rule it broke (OscError), so that the
// caller can count it. liblo's dispatch would hand over messages one by one, after part of a
// bundle may already have been applied, and says only "error": the wrong shape for a counted
// drop of a whole bundle.
//
// Rules (OSC 1.0 spec, "OSC Packets"; what is stricter than liblo is marked *):
//   packet size        a multiple of 4, at least 8 (a bundle at least 16)
//   OSC-string         NUL-terminated within the packet, padded to 4 with NULs*
//   message            address starts with '/', then a type tag string starting with ','*
//                      (OSC 1.0's "no type tags" for old senders is refused), then the
//                      arguments the tags say, each within the packet, nothing left over*
//   argument types     i f s S c r m t h d b T F N I; anything else (arrays '[' ']' included)
//                      is refused
//   bundle             "#bundle\0", time tag, then elements: size (int32 > 0, a multiple of 4,
//                      within the bundle), each element a message or a bundle, nested at most
//                      kMaxBundleDepth deep, at most kMaxMessages messages in all
//
// Views into the packet: the packet must outlive what read() fills in.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace throng::tuio {

enum class OscError : uint8_t {
  None = 0,
  Size,      // empty, not a multiple of 4, or too short
  String,    // an OSC-string without its NUL, or with non-NUL padding
  Address,   // a message address not starting with '/'
  TypeTags,  // no ',' type tag string, or an unknown type
  Argument,  // an argument running past the end, or bytes left over after the last
  Bundle,    // a bad "#bundle" header or element size
  Depth,     // bundles nested too deep
  TooMany,   // more than kMaxMessages messages
};
const char* osc_error_name(OscError e);

inline constexpr size_t kMaxBundleDepth = 8;
inline constexpr size_t kMaxMessages = 4096;

struct OscArg {
  char type = 0;                  // the type tag
  int32_t i = 0;                  // i, c, r, m (as raw 32 bits)
  float f = 0;                    // f
  uint64_t t = 0;                 // t, h (raw 64 bits), d (bits of the double)
  std::string_view s;             // s, S
  std::span<const uint8_t> blob;  // b
};

struct OscMessageView {
  std::string_view address;
  std::string_view types;  // without the ','
  size_t first_arg = 0;    // index into OscPacket::args
  [[nodiscard]] size_t arg_count() const { return types.size(); }
};

struct OscPacket {
  bool bundle = false;                   // the top level is a bundle
  uint64_t time_tag = 0;                 // of the top-level bundle
  std::vector<OscMessageView> messages;  // in order, flattened out of nested bundles
  std::vector<OscArg> args;              // all messages' arguments, in order
  [[nodiscard]] const OscArg& arg(const OscMessageView& m, size_t k) const {
    return args[m.first_arg + k];
  }
};

// Reads one datagram into `out` (cleared first). OscError::None when it is valid.
OscError read_packet(std::span<const uint8_t> datagram, OscPacket& out);

}  // namespace throng::tuio
