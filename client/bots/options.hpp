#pragma once
// throng-bots command line.

#include <cstdint>
#include <string>

namespace throng::bots {

struct Options {
  std::string server = "127.0.0.1:7777";  // HOST:PORT ([v6]:PORT for IPv6 literals)
  uint32_t spectators = 10;
  uint32_t players = 0;
  double seconds = 10.0;          // whole run, ramp included
  double ramp_seconds = 2.0;      // connections spread evenly over this
  double verify_fraction = 0.05;  // clients that decode and verify (at least one)
  unsigned threads = 1;           // io threads (one io_context each)
  uint64_t seed = 1;
  bool json = false;
  std::string log_level = "info";
  // Derived from `server`.
  std::string host;
  uint16_t port = 0;
};

}  // namespace throng::bots
