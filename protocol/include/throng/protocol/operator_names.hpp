#pragma once
// Operator ops by the names people type and read (kebab-case): the server's log of every
// command, and the operator command line (throng-operator) that sends them by name.

#include <optional>
#include <string_view>

#include "throng/protocol/control.hpp"

namespace throng::protocol {

// "pause", "set-mode", "relearn-background", …; "unknown" for a value outside the enum.
[[nodiscard]] std::string_view operator_op_name(OperatorOp op);
// The op of a name operator_op_name gives; nullopt for any other text.
[[nodiscard]] std::optional<OperatorOp> operator_op_from_name(std::string_view name);

}  // namespace throng::protocol
