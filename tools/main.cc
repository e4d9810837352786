// preflight — one binary, sub-commands (tools/cmd_*.cc). Exit codes: 0 success, 1 a gate or
// check failed, 2 bad input (file, key, value named on stderr), 3 environment failure.
#include <cstdio>
#include <iostream>

#include "sim/error.h"
#include "sim/version.h"
#include "tools/command.h"

int main(int argc, char** argv) {
  using namespace preflight;
  CLI::App app{"preflight — simulation-backed synthetic test harness for robotic aircraft inspection"};
  app.require_subcommand(1);
  app.set_version_flag("--version", [] {
    std::string s = "preflight " + VersionString() + "\n";
    for (const auto& [name, version] : DependencyVersions()) s += "  " + name + " " + version + "\n";
    return s.substr(0, s.size() - 1);
  });
  int exit_code = 0;
  cli::SetupAll(app, &exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "preflight: " << e.what() << " (see --help)\n";
    return 2;
  } catch (const InputError& e) {
    std::cerr << "preflight: error: " << e.what() << "\n";
    return 2;
  } catch (const RuntimeFailure& e) {
    std::cerr << "preflight: failure: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "preflight: internal error: " << e.what() << "\n";
    return 4;
  }
  return exit_code;
}
