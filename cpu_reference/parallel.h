// The CPU reference's one concurrency tool: a loop over [0, n) in blocks the hardware threads
// take in turn. Every kernel here writes each output element from one index alone, so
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

// Calls fn(begin, end) on disjoint blocks of `block` indices (the last one shorter) covering
// [0, n), in parallel: the threads take the blocks in turn from a shared counter, so none idles
// while another still holds a costly range. Costs per index vary (project: a point beyond every
// super-triangle scans thousands of candidates, one inside a few dozen; classify skips the back
// of the head), and so do the cores: on the 2-core VM of bench/README.md one runs about 15 %
// slower than the other, and a loop cut into two fixed halves waited for it (the smoothing onto
// the 40k person took 288-333 ms in halves, 243-254 ms in blocks). Problems of at most `block`
// indices stay on the calling thread. fn must not throw.
template <typename Fn>
void parallel_for(int64_t n, int64_t block, Fn&& fn) {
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
