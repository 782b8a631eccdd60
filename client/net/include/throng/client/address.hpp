#pragma once
// "HOST:PORT" and "[V6]:PORT" as clients take a server's address on their command line.

#include <cstdint>
#include <string>

namespace throng::client {

// False (host and port untouched) unless the text is HOST:PORT with a port in 1..65535.
bool split_host_port(const std::string& text, std::string& host, uint16_t& port);

}  // namespace throng::client
