#include "scenarios/campaign.h"

#include <algorithm>

#include "sim/parallel.h"

namespace preflight {

void RunCampaign(size_t count, const std::function<CampaignCase(size_t)>& make_case, const RunOptions& options,
                 int jobs, const std::function<void(int64_t, const CaseOutcome&)>& sink,
                 const std::string& only_target) {
  const int threads = static_cast<int>(std::min<size_t>(static_cast<size_t>(std::max(1, jobs)), std::max<size_t>(1, count)));
  RunOptions mine = options;
  if (threads > 1) {
    mine.scan_threads = std::max(1, ResolveThreads(0) / threads);
    mine.inspector.num_threads = mine.scan_threads;
  }
  ParallelWorkers(count, threads, [&](const std::function<size_t()>& claim) {
    Runner runner(mine);
    for (size_t i = claim(); i < count; i = claim()) {
      const CampaignCase c = make_case(i);
      sink(c.order, runner.Run(c.record, c.case_id, only_target));
    }
  });
}

}  // namespace preflight
