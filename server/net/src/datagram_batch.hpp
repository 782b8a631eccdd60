#pragma once
// Outgoing UDP datagrams gathered over one snapshot tick and sent with Linux sendmmsg(2): one
// system call per up to 1024 datagrams instead of one each. Every datagram is two pieces
// (scatter/gather): a per-client head copied into the batch, and a body that is shared
// between clients (an encoded snapshot part) and must stay alive until flush().
//
// Sends never block (MSG_DONTWAIT): when the socket buffer is full (EAGAIN/ENOBUFS) the rest
// of the batch is dropped and counted, since a late snapshot is worth less than the next one.

#include <netinet/in.h>
#include <sys/socket.h>

#include <cstdint>
#include <span>
#include <vector>

#include <boost/asio/ip/udp.hpp>

#include "atomic_counters.hpp"

namespace throng::net::detail {

class DatagramBatch {
public:
  DatagramBatch(int fd, AtomicCounters& counters) : fd_(fd), counters_(counters) {}

  void add(const boost::asio::ip::udp::endpoint& to, std::span<const uint8_t> head,
           std::span<const uint8_t> body = {});
  void flush();
  [[nodiscard]] size_t pending() const { return items_.size(); }

private:
  struct Item {
    sockaddr_storage addr{};
    socklen_t addr_len = 0;
    size_t head_offset = 0, head_len = 0;
    std::span<const uint8_t> body;
  };
  int fd_;
  AtomicCounters& counters_;
  std::vector<Item> items_;
  std::vector<uint8_t> heads_;  // arena; addresses taken only in flush()
  std::vector<mmsghdr> msgs_;
  std::vector<iovec> iov_;
};

// One datagram now, without blocking; false (and counted) when it could not be sent.
bool send_now(int fd, const boost::asio::ip::udp::endpoint& to, std::span<const uint8_t> bytes,
              AtomicCounters& counters);

}  // namespace throng::net::detail
