#include "rl/ppo_loss.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <vector>

namespace rewardc::rl {

LossStats AddLossGradient(const ActorCritic& model, const LossChunk& chunk,
                          const LossSettings& settings, ActorCriticWorkspace& ws, Matrix& d_mean,
                          Matrix& d_value, float* grads) {
  const int n = static_cast<int>(chunk.obs.cols());
  const int act_dim = model.act_dim();
  assert(ws.batch == n && d_mean.cols() == n && d_value.cols() == n && "scratch sized for n");
  const float inv_m = 1.0f / static_cast<float>(settings.minibatch_size);

  // log σ and 1/σ per action dim, on the stack
  assert(act_dim <= kMaxLossActDim && "action dimension within the loss's fixed scratch");
  float ls[kMaxLossActDim];
  float is[kMaxLossActDim];
  float sum_log_std = 0.0f;
  for (int j = 0; j < act_dim; ++j) {
    ls[j] = model.log_std(j);
    is[j] = std::exp(-ls[j]);
    sum_log_std += ls[j];
  }

  ActorCriticForward(model, chunk.obs, ws);
  const Matrix& mean = ws.mean();
  const Matrix& value = ws.value();
  LossStats stats;
  double dls[kMaxLossActDim] = {};  // Σ over the chunk of d loss / d log σ_j

  for (int i = 0; i < n; ++i) {
    // new log-probability of the stored action; d_mean keeps z for the gradient below
    float* z = &d_mean(0, i);
    for (int j = 0; j < act_dim; ++j) z[j] = (chunk.actions(j, i) - mean(j, i)) * is[j];
    const float log_prob = GaussianLogProb({z, static_cast<size_t>(act_dim)}, sum_log_std);
    const float log_ratio = log_prob - chunk.old_log_prob[i];
    const float ratio = std::exp(log_ratio);
    stats.kl += static_cast<double>((ratio - 1.0f) - log_ratio) * inv_m;

    // clipped surrogate: the gradient vanishes where the clipped term is the minimum
    const float adv = chunk.advantages[i];
    const float clipped_ratio =
        std::clamp(ratio, 1.0f - settings.ratio_clip, 1.0f + settings.ratio_clip);
    const float surrogate = adv * ratio;
    const float surrogate_clipped = adv * clipped_ratio;
    stats.policy_loss -= std::min(surrogate, surrogate_clipped) * inv_m;
    const bool outside = ratio != clipped_ratio;
    if (outside) stats.clipped += 1.0;
    const bool passes = !(outside && surrogate_clipped < surrogate);
    const float d_log_prob = passes ? -adv * ratio * inv_m : 0.0f;
    // d log π / d mean_j = z_j / σ_j ; d log π / d log σ_j = z_j² - 1
    for (int j = 0; j < act_dim; ++j) {
      const float z = d_mean(j, i);
      d_mean(j, i) = d_log_prob * z * is[j];
      dls[j] += static_cast<double>(d_log_prob * (z * z - 1.0f));
    }

    // value loss, with the prediction clipped around the rollout's value
    const float predicted = value(0, i);
    float used = predicted;
    bool value_passes = true;
    if (settings.clip_values) {
      const float delta = predicted - chunk.old_values[i];
      const float clipped_delta = std::clamp(delta, -settings.value_clip, settings.value_clip);
      used = chunk.old_values[i] + clipped_delta;
      value_passes = delta == clipped_delta;
    }
    const float error = used - chunk.returns[i];
    stats.value_loss += settings.value_loss_scale * error * error * inv_m;
    d_value(0, i) = value_passes ? 2.0f * settings.value_loss_scale * error * inv_m : 0.0f;
  }

  // entropy of a diagonal Gaussian: Σ_j (0.5 + 0.5 log 2π + log σ_j), the same for every state
  const double entropy = act_dim * (0.5 + kHalfLog2Pi) + sum_log_std;
  stats.entropy_loss = -settings.entropy_loss_scale * entropy * n * inv_m;

  ActorCriticBackward(model, chunk.obs, ws, d_mean, d_value, grads);
  const ParamVector& params = model.params();
  for (int j = 0; j < act_dim; ++j) {
    const size_t k = model.log_std_offset() + j;
    // the clamp on log σ passes no gradient outside its limits
    if (params[k] < kMinLogStd || params[k] > kMaxLogStd) continue;
    const double d_entropy = -settings.entropy_loss_scale * n * inv_m;
    grads[k] += static_cast<float>(dls[j] + d_entropy);
  }
  return stats;
}

}  // namespace rewardc::rl
