#include "tools/command.h"

#include <algorithm>
#include <vector>

namespace preflight::cli {
namespace {
struct Entry {
  int order;
  std::string name;
  CommandSetup setup;
};
std::vector<Entry>& Registry() {
  static std::vector<Entry> r;
  return r;
}
}  // namespace

CommandRegistrar::CommandRegistrar(int order, const char* name, CommandSetup setup) {
  Registry().push_back({order, name, std::move(setup)});
}

void SetupAll(CLI::App& root, int* exit_code) {
  auto entries = Registry();
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    return a.order != b.order ? a.order < b.order : a.name < b.name;
  });
  for (const auto& e : entries) e.setup(root, exit_code);
}

}  // namespace preflight::cli
