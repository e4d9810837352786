#pragma once
/// @file Sub-command registry of the `preflight` binary. Each tools/cmd_*.cc file registers its
/// sub-commands with a static PREFLIGHT_COMMAND(...) so that adding a command touches one file.
///
/// A command's callback throws InputError for bad input (exit 2) and RuntimeFailure for
/// environment failures (exit 3); it returns the process exit code otherwise.

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace preflight::cli {

/// Called once at start-up with the root app; adds one sub-command (and its callback setting
/// `*exit_code`).
using CommandSetup = std::function<void(CLI::App& root, int* exit_code)>;

struct CommandRegistrar {
  CommandRegistrar(int order, const char* name, CommandSetup setup);
};

/// Registered commands sorted by order.
void SetupAll(CLI::App& root, int* exit_code);

}  // namespace preflight::cli

#define PREFLIGHT_CONCAT_(a, b) a##b
#define PREFLIGHT_CONCAT(a, b) PREFLIGHT_CONCAT_(a, b)
/// Registers a sub-command setup function at static-initialization time.
#define PREFLIGHT_COMMAND(order, name, fn) \
  static ::preflight::cli::CommandRegistrar PREFLIGHT_CONCAT(kRegistrar_, __LINE__)(order, name, fn)
