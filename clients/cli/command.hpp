#pragma once
// Subcommands register themselves, so a new one is a new file and nothing else.

#include <CLI/CLI.hpp>
#include <vector>

namespace echotwin::cli {

using CommandSetup = void (*)(CLI::App& root);

inline std::vector<CommandSetup>& command_registry() {
  static std::vector<CommandSetup> all;
  return all;
}

struct RegisterCommand {
  explicit RegisterCommand(CommandSetup setup) { command_registry().push_back(setup); }
};

/// Thrown from a subcommand's callback to end with an exit status after printing its own message.
struct ExitStatus {
  int code;
};

}  // namespace echotwin::cli
