#pragma once
// Wall-clock timing for stage times and benchmarks.
#include <chrono>

namespace vsgrasp {

using Clock = std::chrono::steady_clock;

// Milliseconds elapsed since t0.
inline double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace vsgrasp
