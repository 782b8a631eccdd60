#include "datagram_batch.hpp"

#include <cerrno>
#include <cstring>

namespace throng::net::detail {

namespace {

constexpr size_t kMaxBatch = 1024;  // UIO_MAXIOV: the most messages one sendmmsg takes

void copy_address(const boost::asio::ip::udp::endpoint& to, sockaddr_storage& addr,
                  socklen_t& len) {
  len = static_cast<socklen_t>(to.size());
  std::memcpy(&addr, to.data(), to.size());
}

}  // namespace

void DatagramBatch::add(const boost::asio::ip::udp::endpoint& to, std::span<const uint8_t> head,
                        std::span<const uint8_t> body) {
  Item item;
  copy_address(to, item.addr, item.addr_len);
  item.head_offset = heads_.size();
  item.head_len = head.size();
  item.body = body;
  heads_.insert(heads_.end(), head.begin(), head.end());
  items_.push_back(item);
}

void DatagramBatch::flush() {
  const size_t n = items_.size();
  msgs_.assign(n, mmsghdr{});
  iov_.assign(2 * n, iovec{});
  for (size_t i = 0; i < n; ++i) {
    Item& it = items_[i];
    iov_[2 * i] = {heads_.data() + it.head_offset, it.head_len};
    iov_[2 * i + 1] = {const_cast<uint8_t*>(it.body.data()), it.body.size()};
    msghdr& h = msgs_[i].msg_hdr;
    h.msg_name = &it.addr;
    h.msg_namelen = it.addr_len;
    h.msg_iov = &iov_[2 * i];
    h.msg_iovlen = it.body.empty() ? 1 : 2;
  }
  size_t done = 0;
  while (done < n) {
    const auto chunk = static_cast<unsigned>(std::min(kMaxBatch, n - done));
    const int sent = ::sendmmsg(fd_, &msgs_[done], chunk, MSG_DONTWAIT);
    if (sent > 0) {
      for (size_t i = done; i < done + static_cast<size_t>(sent); ++i) {
        AtomicCounters::add(counters_.datagrams_out);
        AtomicCounters::add(counters_.bytes_out, msgs_[i].msg_len);
      }
      done += static_cast<size_t>(sent);
      continue;
    }
    if (sent < 0 && errno == EINTR) continue;
    if (sent < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) {
      AtomicCounters::add(counters_.send_drops, n - done);  // socket full: drop the rest
      break;
    }
    // Any other error belongs to the first message (a bad address, say): skip it alone.
    AtomicCounters::add(counters_.send_drops);
    ++done;
  }
  items_.clear();
  heads_.clear();
}

bool send_now(int fd, const boost::asio::ip::udp::endpoint& to, std::span<const uint8_t> bytes,
              AtomicCounters& counters) {
  for (;;) {
    const ssize_t n = ::sendto(fd, bytes.data(), bytes.size(), MSG_DONTWAIT, to.data(),
                               static_cast<socklen_t>(to.size()));
    if (n >= 0) {
      AtomicCounters::add(counters.datagrams_out);
      AtomicCounters::add(counters.bytes_out, static_cast<uint64_t>(n));
      return true;
    }
    if (errno == EINTR) continue;
    AtomicCounters::add(counters.send_drops);
    return false;
  }
}

}  // namespace throng::net::detail
