#pragma once
// A small OSC 1.0 writer: just what TUIO 1.1 / 2.0 and the show-control events need (int32
// 'i', float32 'f', string 's' and, for TUIO 2.0's frame, time tag 't' arguments; messages and
// bundles with the immediate time tag).
// Big-endian, every field padded to 4 bytes, strings NUL-terminated then padded (OSC 1.0
// spec, "OSC-string"). The tests check its bytes against liblo's serialiser and decode every
// datagram with liblo.
//
// Layout of a bundle (all integers big-endian):
//
//   "#bundle\0"  time tag (u64, 1 = immediately)  { size i32, message bytes }…
//   message:     address (OSC-string)  ",types" (OSC-string)  arguments (4-byte aligned)
//
// Sizes are computable before writing (message_size), which is what the TUIO encoder uses to
// split agents into sources that fit a datagram.

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

namespace throng::tuio {

inline constexpr uint64_t kImmediately = 1;       // OSC time tag: "now"
inline constexpr size_t kBundleHeaderBytes = 16;  // "#bundle\0" + time tag
inline constexpr size_t kBundleElementSizeBytes = 4;

// Bytes of an OSC-string holding `length` characters: the NUL and padding to 4 included.
constexpr size_t osc_string_size(size_t length) {
  return (length + 4) & ~size_t{3};
}

// Bytes of one message: address, type tag string (',' + one char per argument) and the
// arguments' bytes (4 for each i and f; an OSC-string's padded size for each s).
constexpr size_t message_size(size_t address_length, size_t arguments, size_t argument_bytes) {
  return osc_string_size(address_length) + osc_string_size(1 + arguments) + argument_bytes;
}

// Appends OSC to a byte vector. One message at a time: begin(address, types), then exactly the
// arguments the types say, in order. Inside a bundle, begin_bundle() first; every message's
// size prefix is filled in when the next one begins or at finish().
class Writer {
public:
  explicit Writer(std::vector<uint8_t>& out) : out_(out) {}

  void begin_bundle(uint64_t time_tag = kImmediately);
  void begin(std::string_view address, std::string_view types);  // types without the ','
  void add_int(int32_t v);
  void add_float(float v);
  void add_string(std::string_view s);
  void add_time_tag(uint64_t t);  // 't': NTP seconds (high 32 bits) and fraction
  void finish();                  // closes the last message of a bundle (no-op outside one)

private:
  void put_u32(uint32_t v);
  void put_string(std::string_view s);
  void close_element();

  std::vector<uint8_t>& out_;
  bool in_bundle_ = false;
  size_t element_start_ = 0;  // offset of the current element's size prefix; 0: none open
  bool element_open_ = false;
};

}  // namespace throng::tuio
