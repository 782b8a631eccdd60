// Writes the seed corpora (tests/fuzz/corpus/<target>/) with the real encoders, so the fuzzers
// start from well-formed inputs. Run: throng-fuzz-corpus <output dir>; commit the files.

#include <cstdio>
#include <string>

#include "fuzz_common.hpp"
#include "throng/protocol/control.hpp"
#include "throng/protocol/packet.hpp"

using namespace throng;
using namespace throng::protocol;

namespace {
void write(const std::string& path, std::span<const uint8_t> bytes) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) {
    std::perror(path.c_str());
    std::exit(1);
  }
  std::fwrite(bytes.data(), 1, bytes.size(), f);
  std::fclose(f);
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUTPUT_DIR (with snapshot/, frames/, packets/ in it)\n",
                 argv[0]);
    return 2;
  }
  const std::string out = argv[1];
  const View base = fuzz::fuzz_baseline();
  View target = base;
  target.tick = fuzz::kTargetTick;
  for (auto& a : target.agents) {
    a.x = predict_position(a.x, a.vx, 2, 60);
    a.vx = static_cast<int16_t>(a.vx + (a.id % 3) - 1);
    if (a.vx != 0 || a.vy != 0) a.heading = heading_of(a.vx, a.vy);
  }
  target.agents.erase(target.agents.begin() + 5);
  AgentState added = base.agents[7];
  added.id = base.agents[7].id + 1;
  target.agents.insert(target.agents.begin() + 8, added);
  const auto delta = encode_snapshot(fuzz::kQuant, &base, target, 777);
  const auto full = encode_snapshot(fuzz::kQuant, nullptr, target, 777);
  const auto small = encode_snapshot(fuzz::kQuant, &base, target, 777, EncodeOptions{60});
  write(out + "/snapshot/delta", delta.parts[0]);
  write(out + "/snapshot/full", full.parts[0]);
  write(out + "/snapshot/small_part", small.parts.at(small.parts.size() / 2));
  EncodeOptions exact_headings;
  exact_headings.heading_tolerance = 0;  // explicit headings wherever the derived one is off
  write(out + "/snapshot/delta_explicit_headings",
        encode_snapshot(fuzz::kQuant, &base, target, 777, exact_headings).parts[0]);
  View empty;
  empty.tick = fuzz::kTargetTick;
  write(out + "/snapshot/empty", encode_snapshot(fuzz::kQuant, nullptr, empty, 0).parts[0]);

  std::vector<uint8_t> stream;
  Welcome w;
  w.session_id = 9;
  w.scene.name = "fuzz";
  w.scene.max_x = 10;
  w.scene.max_y = 10;
  w.scene.walls = {{0, 0, 10, 0}};
  w.scene.zones = {{"z", 1, 1, 2, 2}};
  w.scene.teams = {{1, "red", 0xFF0000}};
  for (const ControlMessage& m :
       {ControlMessage(Hello{kProtocolVersion, Role::Operator, "op", "secret"}), ControlMessage(w),
        ControlMessage(Event{EventKind::Score, 5, 6, 7, "goal"}),
        ControlMessage(OperatorCommand{1, OperatorOp::SpawnAgents, 3, 1, 2, ""}),
        ControlMessage(ServerStats{}), ControlMessage(Bye{ByeReason::Kicked, "bye"}),
        ControlMessage(TrackSet{"cam",
                                4,
                                1'700'000'000'000'000ull,
                                {{1, TrackState::Confirmed, 1.5f, 2.5f, 0.5f, 0},
                                 {2, TrackState::Lost, 3, 4, 0, -0.25f}}})}) {
    const auto f = encode_frame(m);
    stream.insert(stream.end(), f.begin(), f.end());
  }
  write(out + "/frames/stream", stream);
  const auto hello = encode_frame(Hello{});
  write(out + "/frames/hello_body", std::span(hello).subspan(4));
  OperatorCommand zone{2, OperatorOp::MoveZone, 0, 5, 6, "goal"};
  zone.radius = 1.5f;
  zone.value = 0.25f;
  const auto zone_frame = encode_frame(zone);
  write(out + "/frames/operator_move_zone", zone_frame);
  const auto tracks =
      encode_frame(TrackSet{"cam", 9, 1, {{7, TrackState::Tentative, -1, 0.5f, 2, 0}}});
  write(out + "/frames/track_set", tracks);

  const SessionKey key = fuzz::fuzz_key();
  std::array<uint8_t, kTokenBytes> token{};
  write(out + "/packets/connect", write_connect_request(key, 9, 1, token));
  write(out + "/packets/challenge", write_challenge(key, 9, 1, Cookie{}));
  ClientUpdate u;
  u.has_ack = true;
  u.input = ClientInput{100, -100, 1};
  u.viewport = Viewport{0, 0, 5, 5};
  write(out + "/packets/update", write_client_update(key, 9, 2, u));
  write(out + "/packets/sealed_snapshot",
        write_sealed_snapshot(key, SnapshotPacketHeader{9, 3, 1, 0, 2}, delta.parts[0]));
  return 0;
}
