#include "rl/policy.h"

#include <algorithm>
#include <cassert>

namespace rewardc::rl {
namespace {

void ForwardRaw(const Policy& policy, std::span<const float> obs, int n, ActScratch& scratch) {
  if (scratch.obs.cols() != n || scratch.obs.rows() != policy.model.obs_dim()) {
    scratch.obs.resize(policy.model.obs_dim(), n);
    scratch.ws.Resize(policy.model, n);
  }
  ForwardObservations(policy, obs, n, scratch.obs, scratch.ws);
}

}  // namespace

void ForwardObservations(const Policy& policy, std::span<const float> raw_obs, int n,
                         Eigen::Ref<Matrix> obs, ActorCriticWorkspace& ws) {
  [[maybe_unused]] const int d = policy.model.obs_dim();
  assert(static_cast<int>(raw_obs.size()) == n * d && "n rows of obs_dim values");
  assert(obs.rows() == d && obs.cols() == n && obs.outerStride() == d && "contiguous columns");
  // env rows (n x d, row-major) are the columns of obs (d x n)
  std::copy(raw_obs.begin(), raw_obs.end(), obs.data());
  if (policy.normalize_observations) {
    policy.obs_normalizer.Normalize({obs.data(), raw_obs.size()}, n);
  }
  ActorCriticForward(policy.model, obs, ws);
}

float ValueFromHead(const Policy& policy, float head) {
  return policy.normalize_values ? static_cast<float>(policy.value_normalizer.Denormalize(head))
                                 : head;
}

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
  for (int e = 0; e < n; ++e) values[e] = ValueFromHead(policy, v(0, e));
}

}  // namespace rewardc::rl
