#include "rl/policy.h"

#include <algorithm>
#include <cassert>

namespace rewardc::rl {
namespace {

void ForwardRaw(const Policy& policy, std::span<const float> obs, int n, ActScratch& scratch) {
  const int d = policy.model.obs_dim();
  assert(static_cast<int>(obs.size()) == n * d && "n rows of obs_dim values");
  if (scratch.obs.cols() != n || scratch.obs.rows() != d) {
    scratch.obs.resize(d, n);
    scratch.ws.Resize(policy.model, n);
  }
  std::copy(obs.begin(), obs.end(), scratch.obs.data());
  if (policy.normalize_observations) {
    policy.obs_normalizer.Normalize({scratch.obs.data(), obs.size()}, n);
  }
  ActorCriticForward(policy.model, scratch.obs, scratch.ws);
}

}  // namespace

void Act(const Policy& policy, std::span<const float> obs, int n, std::span<float> actions,
         ActScratch& scratch) {
  ForwardRaw(policy, obs, n, scratch);
  const Matrix& mean = scratch.ws.mean();
  assert(actions.size() == static_cast<size_t>(mean.size()) && "n rows of act_dim values");
  std::copy(mean.data(), mean.data() + mean.size(), actions.begin());
}

void Value(const Policy& policy, std::span<const float> obs, int n, std::span<float> values,
           ActScratch& scratch) {
  ForwardRaw(policy, obs, n, scratch);
  const Matrix& v = scratch.ws.value();
  for (int e = 0; e < n; ++e) {
    values[e] = policy.normalize_values
                    ? static_cast<float>(policy.value_normalizer.Denormalize(v(0, e)))
                    : v(0, e);
  }
}

}  // namespace rewardc::rl
