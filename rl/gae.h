// Generalised advantage estimation over a rollout of T steps of N envs.
//
// Consumes: per-step rewards, values, termination and time-out flags, the
// values of the final observations of timed-out episodes, and the values of
// the observations after the last step. Produces: advantages and returns
// (advantage + value). All arrays are (T x N), step-major: [t * N + e].
//
// At step t of env e, with V' the value of what follows the step:
//   terminated:  V' = 0                       (nothing follows a failure)
//   truncated:   V' = final_values[t, e]      (the episode was cut, not ended)
//   otherwise:   V' = values[t + 1, e], or last_values[e] at t = T - 1
//   delta = r + gamma * V' - V
//   A[t] = delta + gamma * lambda * A[t + 1], the A[t + 1] term dropped when
//          the episode ended at t (either flag) or t = T - 1.
#pragma once

#include <cstdint>
#include <span>

namespace rewardc::rl {

struct GaeInputs {
  int steps = 0;                        // T
  int envs = 0;                         // N
  float gamma = 0.99f;                  // discount
  float lambda = 0.95f;                 // GAE mixing
  std::span<const float> rewards;       // (T x N)
  std::span<const float> values;        // (T x N) values of the observations acted on
  std::span<const uint8_t> terminated;  // (T x N)
  std::span<const uint8_t> truncated;   // (T x N)
  std::span<const float> final_values;  // (T x N) read only where truncated and not terminated
  std::span<const float> last_values;   // (N) values after the last step
};

void ComputeGae(const GaeInputs& in, std::span<float> advantages, std::span<float> returns);

}  // namespace rewardc::rl
