#pragma once
/// @file The project's one parallel loop (issue 21: one thread pool, not four). Work items are
/// indices; a work item's result must depend only on its index (its seed is derived from it), so
/// outputs do not depend on the thread count. The first exception a worker throws stops the
/// others from claiming more work and is rethrown to the caller.

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace preflight {

/// `requested` if > 0, else the hardware concurrency (at least 1).
inline int ResolveThreads(int requested) {
  if (requested > 0) return requested;
  const unsigned hc = std::thread::hardware_concurrency();
  return hc > 0 ? static_cast<int>(hc) : 1;
}

/// Runs `worker(claim)` on up to `threads` threads (the caller's thread is one of them; fewer
/// when n is smaller). `claim()` hands out the indices 0 .. n−1 once each, dynamically, and
/// returns n when none is left. A worker keeps per-thread state across its indices (a renderer,
/// a runner), which is why this, not a per-index callback, is the primitive.
inline void ParallelWorkers(size_t n, int threads, const std::function<void(const std::function<size_t()>&)>& worker) {
  const int nt = static_cast<int>(std::min<size_t>(static_cast<size_t>(std::max(1, threads)), std::max<size_t>(n, 1)));
  std::atomic<size_t> next{0};
  const std::function<size_t()> claim = [&next, n]() {
    const size_t i = next.fetch_add(1);
    return i < n ? i : n;
  };
  if (nt <= 1) {
    worker(claim);
    return;
  }
  std::exception_ptr error;
  std::mutex mu;
  auto run = [&]() {
    try {
      worker(claim);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu);
      if (!error) error = std::current_exception();
      next = n;
    }
  };
  std::vector<std::thread> pool;
  for (int i = 0; i < nt - 1; ++i) pool.emplace_back(run);
  run();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

/// Calls fn(i) for every i in [0, n) on up to `threads` threads, dynamically claimed.
inline void ParallelChunks(size_t n, int threads, const std::function<void(size_t)>& fn) {
  ParallelWorkers(n, threads, [&fn, n](const std::function<size_t()>& claim) {
    for (size_t i = claim(); i < n; i = claim()) fn(i);
  });
}

/// Calls f(i) for i in [0, n) on `threads` threads (at most one per `grain` indices), each thread
/// a contiguous static range. f writes per-index outputs only. Exceptions are rethrown.
template <typename F>
void ParallelForStatic(int n, int threads, F&& f, int grain = 2000) {
  threads = std::max(1, std::min(threads, n / std::max(grain, 1) + 1));
  if (threads == 1) {
    for (int i = 0; i < n; ++i) f(i);
    return;
  }
  ParallelChunks(static_cast<size_t>(threads), threads, [&](size_t t) {
    const int lo = static_cast<int>(static_cast<int64_t>(n) * static_cast<int64_t>(t) / threads);
    const int hi = static_cast<int>(static_cast<int64_t>(n) * static_cast<int64_t>(t + 1) / threads);
    for (int i = lo; i < hi; ++i) f(i);
  });
}

}  // namespace preflight
