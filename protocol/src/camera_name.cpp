#include "throng/protocol/camera_name.hpp"

namespace throng::protocol {

bool is_camera_name(std::string_view name) {
  if (name.empty() || name.size() > kMaxCameraNameBytes) return false;
  for (const char c : name) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

}  // namespace throng::protocol
