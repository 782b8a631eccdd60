#pragma once
// Little-endian byte serialization for control frames and packet headers. The reader is
// range-checked: a read past the end returns zero and sets failed(), so a decoder reads all its
// fields and checks once (yojimbo's measure/read/write discipline, without the templates).

#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace throng::protocol {

class ByteWriter {
public:
  explicit ByteWriter(std::vector<uint8_t>& out) : out_(out) {}
  void u8(uint8_t v);
  void u16(uint16_t v);
  void u32(uint32_t v);
  void u64(uint64_t v);
  void i16(int16_t v) { u16(static_cast<uint16_t>(v)); }
  void i32(int32_t v) { u32(static_cast<uint32_t>(v)); }
  void f32(float v);                        // IEEE 754 binary32, little-endian
  void bytes(std::span<const uint8_t> b);  // raw, no length
  void str(std::string_view s);             // u16 length + UTF-8 bytes (caller caps length)
  [[nodiscard]] size_t size() const { return out_.size(); }

private:
  std::vector<uint8_t>& out_;
};

class ByteReader {
public:
  explicit ByteReader(std::span<const uint8_t> in) : in_(in) {}
  uint8_t u8();
  uint16_t u16();
  uint32_t u32();
  uint64_t u64();
  int16_t i16() { return static_cast<int16_t>(u16()); }
  int32_t i32() { return static_cast<int32_t>(u32()); }
  float f32();  // any bit pattern; callers check finiteness where it matters
  bool bytes(std::span<uint8_t> out);
  std::string str(size_t max_len);  // fails if the length prefix exceeds max_len
  std::span<const uint8_t> rest();  // the unread bytes; consumes them
  [[nodiscard]] bool failed() const { return failed_; }
  [[nodiscard]] size_t remaining() const { return in_.size() - pos_; }
  [[nodiscard]] size_t position() const { return pos_; }
  void fail() { failed_ = true; }

private:
  std::span<const uint8_t> in_;
  size_t pos_ = 0;
  bool failed_ = false;
};

}  // namespace throng::protocol
