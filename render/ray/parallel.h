#pragma once
/// @file Internal: deterministic fixed-chunk parallel loop for render/ray (not a public API).

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace preflight {
namespace ray_internal {

/// Thread count to use: `requested` if > 0, else hardware concurrency (at least 1).
inline int ResolveThreads(int requested) {
  if (requested > 0) return requested;
  const unsigned hc = std::thread::hardware_concurrency();
  return hc > 0 ? static_cast<int>(hc) : 1;
}

/// Calls fn(chunk) for every chunk in [0, n_chunks) on up to `threads` threads. Chunks are
/// claimed dynamically, but a chunk's work must depend only on its index, so results do not
/// depend on the thread count. The first exception thrown by fn is rethrown here.
inline void ParallelChunks(size_t n_chunks, int threads, const std::function<void(size_t)>& fn) {
  const int nt = static_cast<int>(std::min<size_t>(std::max(1, threads), n_chunks));
  if (nt <= 1) {
    for (size_t c = 0; c < n_chunks; ++c) fn(c);
    return;
  }
  std::atomic<size_t> next{0};
  std::exception_ptr error;
  std::mutex mu;
  auto worker = [&]() {
    for (;;) {
      const size_t c = next.fetch_add(1);
      if (c >= n_chunks) return;
      try {
        fn(c);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!error) error = std::current_exception();
        next = n_chunks;
        return;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int i = 0; i < nt - 1; ++i) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace ray_internal
}  // namespace preflight
