// Small shared pieces of the bench programs: timing, peak memory, the data folder, tables.
#pragma once

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace facexfer::bench {

inline std::filesystem::path data_dir() {
  if (const char* env = std::getenv("FACEXFER_DATA"); env && *env) return env;
  return FACEXFER_BENCH_DATA_DIR;
}

// Median wall time in milliseconds of `fn` over at least `min_reps` runs and ~`min_ms` in all.
inline double median_ms(const std::function<void()>& fn, int min_reps = 3, double min_ms = 200) {
  std::vector<double> t;
  double total = 0;
  while (static_cast<int>(t.size()) < min_reps || (total < min_ms && t.size() < 1000)) {
    auto a = std::chrono::steady_clock::now();
    fn();
    double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count();
    t.push_back(ms);
    total += ms;
  }
  std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
  return t[t.size() / 2];
}

// Peak resident memory of this process so far, MiB.
inline double peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

[[noreturn]] inline void die(const std::string& why) {
  std::fprintf(stderr, "bench: %s\n", why.c_str());
  std::exit(1);
}

}  // namespace facexfer::bench
