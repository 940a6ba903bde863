#pragma once
// The few independent jobs of one instant (the cameras of a frame) run at once.

#include <cstddef>
#include <thread>
#include <vector>

namespace narrate {

/// Calls `one(i)` for every i in [0, n): i = 0 on the calling thread, each other on a thread of
/// its own, and returns when all have. For a handful of heavy jobs (one per camera), not a pool.
template <typename F>
void for_each_on_threads(std::size_t n, F&& one) {
  std::vector<std::thread> threads;
  for (std::size_t i = 1; i < n; ++i) threads.emplace_back([&one, i] { one(i); });
  if (n > 0) one(0);
  for (auto& t : threads) t.join();
}

}  // namespace narrate
