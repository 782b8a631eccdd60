#include "throng/protocol/operator_names.hpp"

#include <array>
#include <utility>

namespace throng::protocol {

namespace {

// In op order: an op appended to the enum (and its count) fails the static_assert until named.
constexpr std::array<std::pair<OperatorOp, std::string_view>, kOperatorOpCount> kNames{{
    {OperatorOp::Pause, "pause"},
    {OperatorOp::Resume, "resume"},
    {OperatorOp::SetMode, "set-mode"},
    {OperatorOp::SpawnAgents, "spawn"},
    {OperatorOp::DespawnAgent, "despawn"},
    {OperatorOp::KickClient, "kick"},
    {OperatorOp::Reset, "reset"},
    {OperatorOp::DespawnArea, "despawn-area"},
    {OperatorOp::SetForceParam, "set-force"},
    {OperatorOp::MoveZone, "move-zone"},
    {OperatorOp::RelearnBackground, "relearn-background"},
}};
static_assert(static_cast<size_t>(kNames.back().first) + 1 == kOperatorOpCount);

}  // namespace

std::string_view operator_op_name(OperatorOp op) {
  for (const auto& [o, name] : kNames) {
    if (o == op) return name;
  }
  return "unknown";
}

std::optional<OperatorOp> operator_op_from_name(std::string_view name) {
  for (const auto& [o, n] : kNames) {
    if (n == name) return o;
  }
  return std::nullopt;
}

}  // namespace throng::protocol
