#include "throng/tuio/osc.hpp"

#include <bit>

namespace throng::tuio {

void Writer::begin_bundle(uint64_t time_tag) {
  static constexpr char kTag[8] = {'#', 'b', 'u', 'n', 'd', 'l', 'e', '\0'};
  out_.insert(out_.end(), kTag, kTag + 8);
  put_u32(static_cast<uint32_t>(time_tag >> 32));
  put_u32(static_cast<uint32_t>(time_tag));
  in_bundle_ = true;
}

void Writer::begin(std::string_view address, std::string_view types) {
  if (in_bundle_) {
    close_element();
    element_start_ = out_.size();
    put_u32(0);  // size, filled in by close_element()
    element_open_ = true;
  }
  put_string(address);
  // The type tag string is ',' followed by the types: written as one OSC-string.
  const size_t start = out_.size();
  out_.push_back(',');
  out_.insert(out_.end(), types.begin(), types.end());
  out_.resize(start + osc_string_size(1 + types.size()), 0);
}

void Writer::add_int(int32_t v) {
  put_u32(static_cast<uint32_t>(v));
}

void Writer::add_float(float v) {
  put_u32(std::bit_cast<uint32_t>(v));
}

void Writer::add_string(std::string_view s) {
  put_string(s);
}

void Writer::add_time_tag(uint64_t t) {
  put_u32(static_cast<uint32_t>(t >> 32));
  put_u32(static_cast<uint32_t>(t));
}

void Writer::finish() {
  close_element();
}

void Writer::put_u32(uint32_t v) {
  const uint8_t b[4] = {static_cast<uint8_t>(v >> 24), static_cast<uint8_t>(v >> 16),
                        static_cast<uint8_t>(v >> 8), static_cast<uint8_t>(v)};
  out_.insert(out_.end(), b, b + 4);
}

void Writer::put_string(std::string_view s) {
  const size_t start = out_.size();
  out_.insert(out_.end(), s.begin(), s.end());
  out_.resize(start + osc_string_size(s.size()), 0);
}

void Writer::close_element() {
  if (!element_open_) return;
  const auto size = static_cast<uint32_t>(out_.size() - element_start_ - 4);
  out_[element_start_ + 0] = static_cast<uint8_t>(size >> 24);
  out_[element_start_ + 1] = static_cast<uint8_t>(size >> 16);
  out_[element_start_ + 2] = static_cast<uint8_t>(size >> 8);
  out_[element_start_ + 3] = static_cast<uint8_t>(size);
  element_open_ = false;
}

}  // namespace throng::tuio
