// The PPO loss of one chunk of a minibatch and its gradient.
//
// Consumes: a chunk's normalised observations, sampled actions, and the
// rollout's log-probabilities, advantages, values and returns (both value
// arrays in the units the value head predicts). Produces: the chunk's share
// of the minibatch loss and its gradient, added into a flat gradient vector.
//
// With r = exp(log π(a|s) - log π_old(a|s)) and M the minibatch size:
//   policy  = -(1/M) Σ min(A r, A clip(r, 1 - ε, 1 + ε))
//   value   = c_v (1/M) Σ (R - V_c)²,  V_c = V_old + clip(V - V_old, ±δ) when clipping
//   entropy = -c_e (1/M) Σ H(π(.|s))
// Chunks of one minibatch use the same M, so the chunk results simply add.
#pragma once

#include <span>

#include "rl/actor_critic.h"

namespace rewardc::rl {

// Largest action dimension the loss supports: its per-dim scratch lives on
// the stack. The robots here have at most 12 actuators.
inline constexpr int kMaxLossActDim = 64;

struct LossSettings {
  float ratio_clip = 0.2f;          // ε
  bool clip_values = true;          // use V_c rather than V
  float value_clip = 0.2f;          // δ
  float value_loss_scale = 1.0f;    // c_v
  float entropy_loss_scale = 0.0f;  // c_e
  int minibatch_size = 1;           // M
};

struct LossChunk {
  MatrixRef obs;                        // (obs_dim x n) normalised
  MatrixRef actions;                    // (act_dim x n)
  std::span<const float> old_log_prob;  // (n)
  std::span<const float> advantages;    // (n) already normalised
  std::span<const float> old_values;    // (n)
  std::span<const float> returns;       // (n)
};

// Sums over the chunk; divide the counters by M for means.
struct LossStats {
  double policy_loss = 0.0;
  double value_loss = 0.0;
  double entropy_loss = 0.0;
  double kl = 0.0;       // Σ (r - 1) - log r, skrl's estimate, already divided by M
  double clipped = 0.0;  // samples with |r - 1| > ε (not divided)
};

// Adds the chunk's gradient into grads (num_params); ws must be sized for
// the chunk, d_mean (act_dim x n) and d_value (1 x n) are scratch.
LossStats AddLossGradient(const ActorCritic& model, const LossChunk& chunk,
                          const LossSettings& settings, ActorCriticWorkspace& ws, Matrix& d_mean,
                          Matrix& d_value, float* grads);

}  // namespace rewardc::rl
