// preflight — one binary, sub-commands (tools/cmd_*.cc). Exit codes: 0 success, 1 a gate or
// check failed, 2 bad input (file, key, value named on stderr), 3 environment failure (incl. out
// of memory and any exception that is not an input error). There is no other exit code.
#include <yaml-cpp/exceptions.h>

#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <iostream>
#include <new>
#include <nlohmann/json.hpp>

#include "sim/error.h"
#include "sim/version.h"
#include "tools/command.h"

namespace {

// A crash is an environment failure too (exit 3, one line): a library that runs out of memory may
// dereference the NULL of a failed malloc instead of throwing (issue 24 re-run: `render` under
// `ulimit -v 600000` died with SIGSEGV inside Mesa's shader linker, exit 139). Nothing was
// committed (outputs go through staging folders); only async-signal-safe calls here.
extern "C" void OnFatalSignal(int sig) {
  const char* name = sig == SIGSEGV ? "SIGSEGV" : sig == SIGBUS ? "SIGBUS" : sig == SIGFPE ? "SIGFPE"
                     : sig == SIGILL ? "SIGILL" : "SIGABRT";
  const char* a = "preflight: failure: the process crashed (";
  const char* b = "); most often a library that ran out of memory (lower --jobs or the image/cloud sizes, or "
                  "free memory); nothing was committed to --out\n";
  ssize_t ignored = ::write(2, a, std::strlen(a));
  ignored = ::write(2, name, std::strlen(name));
  ignored = ::write(2, b, std::strlen(b));
  (void)ignored;
  ::_exit(3);
}

void ExitThreeOnCrash() {
  static char alt_stack[1 << 16];  // the handler runs even when the stack overflowed
  stack_t ss;
  std::memset(&ss, 0, sizeof(ss));
  ss.ss_sp = alt_stack;
  ss.ss_size = sizeof(alt_stack);
  ::sigaltstack(&ss, nullptr);
  struct sigaction sa;
  std::memset(&sa, 0, sizeof(sa));
  sa.sa_handler = OnFatalSignal;
  sa.sa_flags = SA_RESETHAND | SA_ONSTACK;
  sigemptyset(&sa.sa_mask);
  for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) ::sigaction(sig, &sa, nullptr);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace preflight;
  ExitThreeOnCrash();
  CLI::App app{"preflight — simulation-backed synthetic test harness for robotic aircraft inspection"};
  app.require_subcommand(1);
  app.set_version_flag("--version", [] {
    std::string s = "preflight " + VersionString() + "\n";
    for (const auto& [name, version] : DependencyVersions()) s += "  " + name + " " + version + "\n";
    return s.substr(0, s.size() - 1);
  });
  int exit_code = 0;
  cli::SetupAll(app, &exit_code);
  // An unknown sub-command is named (CLI11 says only "A subcommand is required").
  if (argc > 1 && argv[1][0] != '-') {
    std::string valid;
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
      known = known || sub->get_name() == argv[1];
      valid += (valid.empty() ? "" : ", ") + sub->get_name();
    }
    if (!known) {
      std::cerr << "preflight: unknown command '" << argv[1] << "' (valid: " << valid << "; see --help)\n";
      return 2;
    }
  }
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
  } catch (const std::bad_alloc&) {
    // Out of memory is the environment's limit (exit 3), whatever the command (issue 24).
    std::cerr << "preflight: failure: out of memory (the machine could not allocate what this command needs; "
                 "lower --count, --jobs or the image/cloud sizes, or free memory)\n";
    return 3;
  } catch (const nlohmann::json::exception& e) {
    // A JSON value the loaders did not catch themselves (they name file and key): still input.
    std::cerr << "preflight: error: malformed JSON value: " << e.what() << "\n";
    return 2;
  } catch (const YAML::Exception& e) {
    std::cerr << "preflight: error: malformed YAML: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    // Anything else (a file system error, a library's exception) is an environment failure:
    // every exit code is one of 0–3 (README "CLI").
    std::cerr << "preflight: failure: " << e.what() << "\n";
    return 3;
  } catch (...) {
    std::cerr << "preflight: failure: unknown exception\n";
    return 3;
  }
  return exit_code;
}
