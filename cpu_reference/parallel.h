// The CPU reference's one concurrency tool: a loop over [0, n) cut into contiguous ranges, one
// per hardware thread. Every kernel here writes each output element from one index alone, so
// the result does not depend on the number of threads or their order (the parity tests compare
// against it bit for bit where they say so).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

namespace facexfer::ref {

// Threads used by parallel_for: the hardware's (at least 1).
inline int reference_threads() {
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

// Calls fn(begin, end) on disjoint ranges covering [0, n), in parallel. Ranges are at least
// `grain` long, so small problems stay on the calling thread. fn must not throw.
template <typename Fn>
void parallel_for(int64_t n, int64_t grain, Fn&& fn) {
  if (n <= 0) return;
  const int64_t parts = std::clamp<int64_t>(n / std::max<int64_t>(grain, 1), 1, reference_threads());
  if (parts == 1) {
    fn(int64_t{0}, n);
    return;
  }
  std::vector<std::thread> pool;
  pool.reserve(static_cast<size_t>(parts - 1));
  const int64_t step = (n + parts - 1) / parts;
  for (int64_t p = 1; p < parts; ++p) {
    const int64_t b = p * step, e = std::min(n, b + step);
    if (b < e) pool.emplace_back([&fn, b, e] { fn(b, e); });
  }
  fn(int64_t{0}, std::min(n, step));
  for (std::thread& t : pool) t.join();
}

// The same contract as parallel_for, for loops whose cost per index varies (project: a point
// beyond every super-triangle scans thousands of candidates, one inside a few dozen): the
// threads take blocks of `block` indices in turn from a shared counter, so none idles while
// another still holds a costly range. Problems of at most `block` indices stay on the calling
// thread.
template <typename Fn>
void parallel_for_dynamic(int64_t n, int64_t block, Fn&& fn) {
  if (n <= 0) return;
  block = std::max<int64_t>(block, 1);
  const int64_t blocks = (n + block - 1) / block;
  const int64_t threads = std::min<int64_t>(blocks, reference_threads());
  if (threads <= 1) {
    fn(int64_t{0}, n);
    return;
  }
  std::atomic<int64_t> next{0};
  auto work = [&] {
    for (int64_t b; (b = next.fetch_add(1, std::memory_order_relaxed)) < blocks;)
      fn(b * block, std::min(n, (b + 1) * block));
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<size_t>(threads - 1));
  for (int64_t t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
}

}  // namespace facexfer::ref
