#include "rl/gae.h"

#include <cassert>

namespace rewardc::rl {

void ComputeGae(const GaeInputs& in, std::span<float> advantages, std::span<float> returns) {
  const int n = in.envs;
  [[maybe_unused]] const size_t total = static_cast<size_t>(in.steps) * n;
  assert(in.rewards.size() == total && in.values.size() == total && "(T x N) inputs");
  assert(advantages.size() == total && returns.size() == total && "(T x N) outputs");
  assert(static_cast<int>(in.last_values.size()) == n && "one last value per env");
  for (int e = 0; e < n; ++e) {
    float next_advantage = 0.0f;
    for (int t = in.steps - 1; t >= 0; --t) {
      const size_t i = static_cast<size_t>(t) * n + e;
      float next_value;
      bool episode_continues = true;
      if (in.terminated[i]) {
        next_value = 0.0f;
        episode_continues = false;
      } else if (in.truncated[i]) {
        next_value = in.final_values[i];
        episode_continues = false;
      } else if (t == in.steps - 1) {
        next_value = in.last_values[e];
      } else {
        next_value = in.values[i + n];
      }
      const float delta = in.rewards[i] + in.gamma * next_value - in.values[i];
      const float carried = episode_continues ? in.gamma * in.lambda * next_advantage : 0.0f;
      advantages[i] = delta + carried;
      returns[i] = advantages[i] + in.values[i];
      next_advantage = advantages[i];
    }
  }
}

}  // namespace rewardc::rl
