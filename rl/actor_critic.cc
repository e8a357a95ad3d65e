#include "rl/actor_critic.h"

#include <Eigen/QR>
#include <algorithm>
#include <cassert>
#include <cmath>

namespace rewardc::rl {
namespace {

// Fills W (rows x cols) with a random orthogonal matrix times gain: the Q of
// a Gaussian matrix, with the signs fixed by R's diagonal so Q is uniform.
void OrthogonalInit(base::Rng& rng, float gain, int rows, int cols, float* out) {
  const bool tall = rows >= cols;
  const int m = tall ? rows : cols;
  const int n = tall ? cols : rows;
  Eigen::MatrixXd a(m, n);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < m; ++i) a(i, j) = rng.Normal();
  }
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
  Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(m, n);
  const Eigen::MatrixXd r = qr.matrixQR().topRows(n).triangularView<Eigen::Upper>();
  for (int j = 0; j < n; ++j) {
    if (r(j, j) < 0.0) q.col(j) *= -1.0;
  }
  Eigen::Map<Eigen::MatrixXf> w(out, rows, cols);
  if (tall) {
    w = (gain * q).cast<float>();
  } else {
    w = (gain * q.transpose()).cast<float>();
  }
}

void InitMlp(const Mlp& mlp, base::Rng& rng, float last_gain, float* params) {
  const auto& layers = mlp.layers();
  for (size_t i = 0; i < layers.size(); ++i) {
    const DenseLayer& l = layers[i];
    const float gain = i + 1 == layers.size() ? last_gain : std::sqrt(2.0f);
    OrthogonalInit(rng, gain, l.out, l.in, params + l.weight_offset);
    std::fill_n(params + l.bias_offset, l.out, 0.0f);
  }
}

}  // namespace

ActorCritic::ActorCritic(int obs_dim, int act_dim, const NetworkConfig& config)
    : obs_dim_(obs_dim), act_dim_(act_dim), config_(config) {
  size_t offset = 0;
  const std::vector<int>& hidden = config.hidden;
  const std::vector<int> mean_widths = {act_dim};
  const std::vector<int> value_widths = {1};
  if (config.shared) {
    trunk_ = Mlp(obs_dim, hidden, config.activation, config.activation, &offset);
    policy_ = Mlp(trunk_.out(), mean_widths, config.activation, Activation::kIdentity, &offset);
    value_ = Mlp(trunk_.out(), value_widths, config.activation, Activation::kIdentity, &offset);
  } else {
    std::vector<int> widths = hidden;
    widths.push_back(act_dim);
    policy_ = Mlp(obs_dim, widths, config.activation, Activation::kIdentity, &offset);
    widths.back() = 1;
    value_ = Mlp(obs_dim, widths, config.activation, Activation::kIdentity, &offset);
  }
  log_std_offset_ = offset;
  params_.assign(offset + act_dim, 0.0f);
  std::fill(params_.begin() + log_std_offset_, params_.end(), config.initial_log_std);
}

void ActorCritic::Initialize(base::Rng& rng) {
  InitMlp(trunk_, rng, std::sqrt(2.0f), params_.data());
  InitMlp(policy_, rng, 0.01f, params_.data());
  InitMlp(value_, rng, 1.0f, params_.data());
  std::fill(params_.begin() + log_std_offset_, params_.end(), config_.initial_log_std);
}

float ActorCritic::log_std(int j) const {
  return std::clamp(params_[log_std_offset_ + j], kMinLogStd, kMaxLogStd);
}

void ActorCriticWorkspace::Resize(const ActorCritic& model, int batch_size) {
  batch = batch_size;
  trunk.Resize(model.trunk(), batch_size);
  policy.Resize(model.policy_head(), batch_size);
  critic.Resize(model.value_head(), batch_size);
  d_features.resize(model.trunk().out(), batch_size);
  d_value_in.resize(model.trunk().out(), batch_size);
}

void ActorCriticForward(const ActorCritic& model, const MatrixRef& obs, ActorCriticWorkspace& ws) {
  const float* p = model.params().data();
  if (model.trunk().empty()) {
    MlpForward(model.policy_head(), p, obs, ws.policy);
    MlpForward(model.value_head(), p, obs, ws.critic);
  } else {
    MlpForward(model.trunk(), p, obs, ws.trunk);
    const Matrix& features = ws.trunk.out.back();
    MlpForward(model.policy_head(), p, features, ws.policy);
    MlpForward(model.value_head(), p, features, ws.critic);
  }
}

void ActorCriticBackward(const ActorCritic& model, const MatrixRef& obs, ActorCriticWorkspace& ws,
                         const MatrixRef& d_mean, const MatrixRef& d_value, float* grads) {
  const float* p = model.params().data();
  if (model.trunk().empty()) {
    MlpBackward(model.policy_head(), p, obs, ws.policy, d_mean, grads, nullptr);
    MlpBackward(model.value_head(), p, obs, ws.critic, d_value, grads, nullptr);
    return;
  }
  // both heads send a gradient into the shared features; the trunk gets the sum
  const Matrix& features = ws.trunk.out.back();
  MlpBackward(model.policy_head(), p, features, ws.policy, d_mean, grads, &ws.d_features);
  MlpBackward(model.value_head(), p, features, ws.critic, d_value, grads, &ws.d_value_in);
  ws.d_features += ws.d_value_in;
  MlpBackward(model.trunk(), p, obs, ws.trunk, ws.d_features, grads, nullptr);
}

}  // namespace rewardc::rl
