// Wall-clock durations for progress lines and records (seconds as double).
#pragma once

#include <chrono>

namespace rewardc::base {

// Seconds of the steady clock since `start`.
inline double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace rewardc::base
