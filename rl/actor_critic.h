// The PPO model: a Gaussian policy with a state-independent log standard
// deviation, and a value function, either with separate networks or with a
// shared trunk and two linear heads (skrl's shared model).
//
// Consumes: normalised observations (obs_dim x B). Produces: action means
// (act_dim x B) and normalised values (1 x B); backward turns gradients with
// respect to those outputs into parameter gradients. Every parameter lives
// in one flat float32 vector, so Adam, gradient clipping and the policy file
// treat the model as one array.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "base/rng.h"
#include "rl/mlp.h"

namespace rewardc::rl {

struct NetworkConfig {
  std::vector<int> hidden = {64, 64};         // hidden widths (of each network, or of the trunk)
  Activation activation = Activation::kTanh;  // hidden activation
  bool shared = false;                        // one trunk with policy and value heads
  float initial_log_std = 0.0f;               // log σ at initialisation, every action dim
};

// Limits on log σ, as skrl's GaussianMixin (the gradient is zero outside).
inline constexpr float kMinLogStd = -20.0f;
inline constexpr float kMaxLogStd = 2.0f;

class ActorCritic {
 public:
  ActorCritic() = default;
  ActorCritic(int obs_dim, int act_dim, const NetworkConfig& config);

  // Orthogonal weights (gain √2 for hidden layers, 0.01 for the action mean,
  // 1 for the value), zero biases, log σ = initial_log_std.
  void Initialize(base::Rng& rng);

  int obs_dim() const { return obs_dim_; }
  int act_dim() const { return act_dim_; }
  const NetworkConfig& config() const { return config_; }
  size_t num_params() const { return params_.size(); }
  ParamVector& params() { return params_; }
  const ParamVector& params() const { return params_; }

  const Mlp& trunk() const { return trunk_; }  // empty unless shared
  const Mlp& policy_head() const { return policy_; }
  const Mlp& value_head() const { return value_; }
  size_t log_std_offset() const { return log_std_offset_; }
  // log σ clamped to its limits (act_dim).
  float log_std(int j) const;

 private:
  int obs_dim_ = 0;
  int act_dim_ = 0;
  NetworkConfig config_;
  Mlp trunk_;                  // obs -> hidden (shared), or empty
  Mlp policy_;                 // -> action mean
  Mlp value_;                  // -> normalised value
  size_t log_std_offset_ = 0;  // act_dim values after the layers
  ParamVector params_;
};

// ½ log 2π, the Gaussian density's normalising term per dimension.
inline constexpr float kHalfLog2Pi = 0.918938533204672742f;

// log π(a|s) of the Gaussian policy, summed over the action dims (skrl's
// "sum" reduction), from the standardised residuals z_j = (a_j - mean_j) / σ_j
// and Σ_j log σ_j:  Σ_j -z_j² / 2 - Σ_j log σ_j - A ½ log 2π. The rollout
// (which draws z) and the loss (which recomputes it) share this one formula.
inline float GaussianLogProb(std::span<const float> z, float sum_log_std) {
  float sum_sq = 0.0f;
  for (float v : z) sum_sq += v * v;
  return -0.5f * sum_sq - sum_log_std - static_cast<float>(z.size()) * kHalfLog2Pi;
}

// Scratch memory for one batch width.
struct ActorCriticWorkspace {
  MlpWorkspace trunk;
  MlpWorkspace policy;
  MlpWorkspace critic;
  Matrix d_features;  // gradient w.r.t. the trunk output (width x B)
  Matrix d_value_in;  // the value head's share of it (width x B)
  int batch = 0;

  void Resize(const ActorCritic& model, int batch);
  const Matrix& mean() const { return policy.out.back(); }   // (act_dim x B)
  const Matrix& value() const { return critic.out.back(); }  // (1 x B)
};

// Forward pass of both outputs.
void ActorCriticForward(const ActorCritic& model, const MatrixRef& obs, ActorCriticWorkspace& ws);

// Backward pass after ActorCriticForward on the same obs; adds the gradients
// of d_mean (act_dim x B) and d_value (1 x B) into grads (num_params). The
// log σ gradient is the caller's: it does not depend on the networks.
void ActorCriticBackward(const ActorCritic& model, const MatrixRef& obs, ActorCriticWorkspace& ws,
                         const MatrixRef& d_mean, const MatrixRef& d_value, float* grads);

}  // namespace rewardc::rl
