#include "live_view.hpp"

#include <chrono>
#include <cmath>
#include <thread>

#include <spdlog/spdlog.h>

#include "throng/client/io_thread.hpp"

namespace throng::client_app {

namespace {

const char* state_name(client::ConnectionState s) {
  using client::ConnectionState;
  switch (s) {
    case ConnectionState::Idle:
      return "idle";
    case ConnectionState::Connecting:
      return "connecting";
    case ConnectionState::Handshaking:
      return "handshaking";
    case ConnectionState::Streaming:
      return "streaming";
    case ConnectionState::Backoff:
      return "reconnecting";
    case ConnectionState::Rejected:
      return "refused";
    case ConnectionState::Stopped:
      return "stopped";
  }
  return "?";
}

}  // namespace

// One io thread for the session; its teardown gets up to 2 s to go out.
struct LiveView::Io : client::IoThread {
  Io() : IoThread(std::chrono::seconds(2)) {}
};

LiveView::LiveView(const Options& options) : options_(options), io_(std::make_unique<Io>()) {
  address_ = options.host + ":" + std::to_string(options.port);
  if (options.host.find(':') != std::string::npos) {
    address_ = "[" + options.host + "]:" + std::to_string(options.port);
  }
  client::ClientConfig cfg;
  cfg.host = options.host;
  cfg.port = options.port;
  cfg.role = options.role == Role::Player ? protocol::Role::Player : protocol::Role::Spectator;
  cfg.name = options.name;
  cfg.decode = true;
  cfg.reconnect = true;
  delay_s_ = cfg.interpolation_delay_s;
  session_ = std::make_unique<client::Session>(io_->context(), cfg);
  session_->on_event = [this](const protocol::Event& e) { inbox_.push(e); };
  session_->start();
  spdlog::info("connection: connecting to {} as {}", address_,
               options.role == Role::Player ? "player" : "spectator");
}

LiveView::~LiveView() {
  session_->stop();
  session_.reset();  // posts the teardown to the io thread, which Io's destructor lets run
  io_.reset();
}

void LiveView::note_state() {
  const auto now = session_->state();
  if (now == state_) return;
  state_ = now;
  ++state_changes_;
  if (now == client::ConnectionState::Streaming) {
    ever_streamed_ = true;
    spdlog::info("connection: streaming {} (connects {}, reconnects {})", address_,
                 session_->stats().connects, session_->stats().reconnects);
  } else if (now == client::ConnectionState::Rejected) {
    spdlog::error("connection: refused by {}: {}", address_, session_->reason());
  } else {
    const auto why = session_->reason();
    spdlog::info("connection: {} {}{}", state_name(now), address_,
                 why.empty() ? "" : " (" + why + ")");
  }
}

void LiveView::update(bool follow) {
  note_state();
  const auto welcome = session_->welcome();
  if (welcome && (!have_welcome_ || welcome->session_id != welcome_session_)) {
    have_welcome_ = true;
    welcome_session_ = welcome->session_id;
    counters_.set_teams(welcome->scene.teams);
    spdlog::info("connection: welcome from {}: scene '{}', {} Hz ticks, {} Hz snapshots", address_,
                 welcome->scene.name, welcome->tick_rate, welcome->snapshot_rate);
  }
  plans_.update(welcome);
  for (const auto& e : inbox_.take()) counters_.event(e);

  session_->sample(client::Session::clock_s(), sampled_);
  const uint32_t leader = session_->leader_id();
  followed_id_ = follow ? choose_followed(sampled_, leader, followed_id_) : protocol::kNoAgent;
  build_instances(sampled_, Marks{leader, followed_id_}, agents_);
}

void LiveView::send(const render::WorldRect& visible, float move_x, float move_y) {
  const protocol::Viewport v{visible.min_x, visible.min_y, visible.max_x, visible.max_y};
  if (viewport_worth_sending(v, plans_.plan(), viewport_sent_)) {
    if (!viewport_sent_) {
      spdlog::info(
          "viewport: sending ({:.1f}, {:.1f})..({:.1f}, {:.1f}) m and from now on every frame",
          v.min_x, v.min_y, v.max_x, v.max_y);
    }
    session_->set_viewport(v);
    viewport_sent_ = true;
  }
  if (options_.role == Role::Player) session_->set_input(to_client_input(move_x, move_y));
}

const render::AgentInstance* LiveView::followed() const {
  return followed_id_ == protocol::kNoAgent ? nullptr : find_instance(agents_, followed_id_);
}

void LiveView::fill_hud(render::Hud& hud, double frame_s) {
  counters_.frame(frame_s);
  ages_.clear();
  session_->take_age_samples(ages_);
  counters_.network(frame_s, session_->stats(), ages_);
  counters_.fill(hud);
  count_kinds(agents_, hud);
  const auto text = connection_text(state_, ever_streamed_, address_, session_->reason());
  hud.status = text.status;
  hud.overlay = text.overlay;
}

render::SnapshotFile LiveView::snapshot_file() const {
  render::SnapshotFile f;
  if (const auto* p = plans_.plan()) f.plan = *p;
  f.agents = agents_;
  f.mode = counters_.mode();
  if (const auto view = session_->latest_view()) {
    const auto welcome = session_->welcome();
    const double rate = welcome ? welcome->tick_rate : 60.0;
    const auto behind = static_cast<uint32_t>(std::lround(delay_s_ * rate));
    f.tick = view->tick >= behind ? view->tick - behind : 0;
  }
  return f;
}

}  // namespace throng::client_app
