#pragma once
/// @file The campaign runner (issue 21): the one way cases go through the closed loop, used by
/// `run`, `sweep`, `reproduce` and the demo. Cases run on `jobs` workers (sim/parallel.h), each
/// with its own Runner (one aircraft build, scanner and renderer per worker); a case's outcome
/// depends only on the case and the options, so the thread count changes no output.

#include <cstdint>
#include <functional>
#include <string>

#include "scenarios/runner.h"

namespace preflight {

/// One case of a campaign: its sort order (sample index), its id (folder and row names) and record.
struct CampaignCase {
  int64_t order = 0;
  std::string case_id;
  CaseRecord record;
};

/// Runs `count` cases, `make_case(i)` building the i-th (called on the worker), and hands every
/// outcome to `sink(order, outcome)` (called from the workers: it must be thread-safe).
/// jobs == 1 runs on the caller's thread with `options` as given; jobs > 1 splits the hardware
/// threads between the workers' scanners and inspectors. `only_target` as Runner::Run.
/// Rethrows the first exception of any case (the others stop claiming cases).
void RunCampaign(size_t count, const std::function<CampaignCase(size_t)>& make_case, const RunOptions& options,
                 int jobs, const std::function<void(int64_t, const CaseOutcome&)>& sink,
                 const std::string& only_target = "");

}  // namespace preflight
