// Session: the thread-safe face of the client. Everything that touches a socket is posted to
// the io_context; what other threads read is copied out under the Impl's lock.

#include "throng/client/session.hpp"

#include <chrono>
#include <utility>

#include <boost/asio/post.hpp>

#include "session_impl.hpp"

namespace throng::client {

Session::Session(boost::asio::io_context& io, ClientConfig config)
    : impl_(std::make_shared<Impl>(io, std::move(config))) {
  impl_->owner = this;
}

Session::~Session() {
  {
    std::lock_guard lock(impl_->owner_mu);
    impl_->owner = nullptr;  // no callback into this object from now on
  }
  stop();
}

double Session::clock_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void Session::start() {
  {
    std::lock_guard lock(impl_->mu);
    if (impl_->state != ConnectionState::Idle) return;
    impl_->state = ConnectionState::Connecting;
  }
  boost::asio::post(impl_->io, [impl = impl_] { impl->start_io(); });
}

void Session::stop() {
  if (impl_->stop_requested.exchange(true)) return;
  {
    std::lock_guard lock(impl_->mu);
    impl_->state = ConnectionState::Stopped;
  }
  boost::asio::post(impl_->io, [impl = impl_] { impl->stop_io(); });
}

ConnectionState Session::state() const {
  std::lock_guard lock(impl_->mu);
  return impl_->state;
}

std::string Session::reason() const {
  std::lock_guard lock(impl_->mu);
  return impl_->reason;
}

void Session::set_input(const protocol::ClientInput& input) {
  std::lock_guard lock(impl_->mu);
  impl_->input = input;
}

void Session::set_viewport(const protocol::Viewport& viewport) {
  std::lock_guard lock(impl_->mu);
  impl_->viewport = viewport;
}

void Session::send_operator_command(const protocol::OperatorCommand& command) {
  boost::asio::post(impl_->io, [impl = impl_, command] { impl->send_command(command); });
}

std::optional<protocol::Welcome> Session::welcome() const {
  std::lock_guard lock(impl_->mu);
  return impl_->welcome;
}

uint32_t Session::leader_id() const {
  std::lock_guard lock(impl_->mu);
  return impl_->leader;
}

ClientStats Session::stats() const {
  std::lock_guard lock(impl_->mu);
  return impl_->stats;
}

void Session::take_age_samples(std::vector<float>& out) {
  std::lock_guard lock(impl_->mu);
  auto& ages = impl_->stats.age_ms;
  out.insert(out.end(), ages.begin(), ages.end());
  ages.clear();
}

std::optional<protocol::ServerStats> Session::server_stats() const {
  std::lock_guard lock(impl_->mu);
  return impl_->server_stats;
}

protocol::ViewPtr Session::latest_view() const {
  std::lock_guard lock(impl_->mu);
  return impl_->latest;
}

void Session::sample(double now_s, std::vector<RenderAgent>& out) const {
  std::lock_guard lock(impl_->mu);
  if (impl_->interp) {
    impl_->interp->sample(now_s, out);
  } else {
    out.clear();
  }
}

}  // namespace throng::client
