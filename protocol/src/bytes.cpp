// Little-endian field serialization (SPEC.md §2). Shifts, not memcpy of host integers, so the
// wire format does not depend on the host's byte order.

#include "throng/protocol/bytes.hpp"

#include <algorithm>
#include <bit>
#include <limits>

namespace throng::protocol {

void ByteWriter::u8(uint8_t v) {
  out_.push_back(v);
}

void ByteWriter::u16(uint16_t v) {
  out_.push_back(static_cast<uint8_t>(v));
  out_.push_back(static_cast<uint8_t>(v >> 8));
}

void ByteWriter::u32(uint32_t v) {
  for (int i = 0; i < 4; ++i) out_.push_back(static_cast<uint8_t>(v >> (8 * i)));
}

void ByteWriter::u64(uint64_t v) {
  for (int i = 0; i < 8; ++i) out_.push_back(static_cast<uint8_t>(v >> (8 * i)));
}

void ByteWriter::f32(float v) {
  u32(std::bit_cast<uint32_t>(v));
}

void ByteWriter::bytes(std::span<const uint8_t> b) {
  out_.insert(out_.end(), b.begin(), b.end());
}

void ByteWriter::str(std::string_view s) {
  // The prefix is 16 bits; a longer string is cut rather than written with a wrong length.
  const size_t n = std::min<size_t>(s.size(), std::numeric_limits<uint16_t>::max());
  u16(static_cast<uint16_t>(n));
  out_.insert(out_.end(), s.begin(), s.begin() + static_cast<std::ptrdiff_t>(n));
}

uint8_t ByteReader::u8() {
  if (failed_ || remaining() < 1) {
    failed_ = true;
    return 0;
  }
  return in_[pos_++];
}

uint16_t ByteReader::u16() {
  if (failed_ || remaining() < 2) {
    failed_ = true;
    return 0;
  }
  const auto v = static_cast<uint16_t>(in_[pos_] | (in_[pos_ + 1] << 8));
  pos_ += 2;
  return v;
}

uint32_t ByteReader::u32() {
  if (failed_ || remaining() < 4) {
    failed_ = true;
    return 0;
  }
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(in_[pos_ + i]) << (8 * i);
  pos_ += 4;
  return v;
}

uint64_t ByteReader::u64() {
  if (failed_ || remaining() < 8) {
    failed_ = true;
    return 0;
  }
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(in_[pos_ + i]) << (8 * i);
  pos_ += 8;
  return v;
}

float ByteReader::f32() {
  return std::bit_cast<float>(u32());
}

bool ByteReader::bytes(std::span<uint8_t> out) {
  if (failed_ || remaining() < out.size()) {
    failed_ = true;
    std::fill(out.begin(), out.end(), uint8_t{0});
    return false;
  }
  std::copy_n(in_.begin() + static_cast<std::ptrdiff_t>(pos_), out.size(), out.begin());
  pos_ += out.size();
  return true;
}

std::string ByteReader::str(size_t max_len) {
  const uint16_t n = u16();
  if (failed_ || n > max_len || remaining() < n) {
    failed_ = true;
    return {};
  }
  std::string s(reinterpret_cast<const char*>(in_.data() + pos_), n);
  pos_ += n;
  return s;
}

std::span<const uint8_t> ByteReader::rest() {
  const auto r = in_.subspan(pos_);
  pos_ = in_.size();
  return r;
}

}  // namespace throng::protocol
