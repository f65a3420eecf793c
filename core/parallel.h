#pragma once
/// parallelFor: runs body(i) for i in [0, count) on `threads` threads (0 = hardware
/// concurrency), handing out indices dynamically so uneven work (elements, image tiles)
/// balances.

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace xiray {

inline int resolveThreadCount(int threads) {
  if (threads > 0) return threads;
  return std::max(1u, std::thread::hardware_concurrency());
}

template <typename Body>
void parallelFor(size_t count, int threads, Body&& body) {
  const int n = std::min<size_t>(resolveThreadCount(threads), std::max<size_t>(count, 1));
  std::atomic<size_t> next{0};
  auto worker = [&] {
    for (size_t i; (i = next.fetch_add(1)) < count;) body(i);
  };
  if (n == 1) {
    worker();
    return;
  }
  std::vector<std::thread> pool;
  pool.reserve(n - 1);
  for (int t = 1; t < n; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
}

}  // namespace xiray
