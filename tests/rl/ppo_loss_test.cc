// Finite-difference check of the whole PPO loss: surrogate (with clipping
// active on some samples), clipped value loss and entropy bonus.
#include "rl/ppo_loss.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "rl/ppo.h"

namespace rewardc::rl {
namespace {

struct Fixture {
  ActorCritic model;
  Matrix obs, actions;
  std::vector<float> old_log_prob, advantages, old_values, returns;
  LossSettings settings;

  explicit Fixture(bool shared) {
    base::Rng rng(21);
    const int n = 24;
    model = ActorCritic(
        3, 2, NetworkConfig{.hidden = {6, 5}, .shared = shared, .initial_log_std = -0.3f});
    model.Initialize(rng);
    for (float& p : model.params()) p += static_cast<float>(0.2 * rng.Normal());
    obs.resize(3, n);
    actions.resize(2, n);
    for (int i = 0; i < obs.size(); ++i) obs.data()[i] = static_cast<float>(rng.Normal());
    for (int i = 0; i < actions.size(); ++i) actions.data()[i] = static_cast<float>(rng.Normal());
    ActorCriticWorkspace ws;
    ws.Resize(model, n);
    ActorCriticForward(model, obs, ws);
    const float ls[2] = {model.log_std(0), model.log_std(1)};
    for (int i = 0; i < n; ++i) {
      const float z[2] = {(actions(0, i) - ws.mean()(0, i)) * std::exp(-ls[0]),
                          (actions(1, i) - ws.mean()(1, i)) * std::exp(-ls[1])};
      // old policy a little different, so that some ratios leave [0.8, 1.2]
      old_log_prob.push_back(GaussianLogProb(z, ls[0] + ls[1]) +
                             static_cast<float>(0.3 * rng.Normal()));
      advantages.push_back(static_cast<float>(rng.Normal()));
      old_values.push_back(ws.value()(0, i) + static_cast<float>(0.3 * rng.Normal()));
      returns.push_back(static_cast<float>(rng.Normal()));
    }
    settings = LossSettings{.ratio_clip = 0.2f,
                            .clip_values = true,
                            .value_clip = 0.2f,
                            .value_loss_scale = 2.0f,
                            .entropy_loss_scale = 0.01f,
                            .minibatch_size = n};
  }

  LossChunk Chunk() const {
    return LossChunk{obs, actions, old_log_prob, advantages, old_values, returns};
  }

  LossStats Run(std::vector<float>* grads) const {
    const int n = static_cast<int>(obs.cols());
    ActorCriticWorkspace ws;
    ws.Resize(model, n);
    Matrix d_mean(2, n), d_value(1, n);
    std::vector<float> scratch(model.num_params(), 0.0f);
    return AddLossGradient(model, Chunk(), settings, ws, d_mean, d_value,
                           grads ? grads->data() : scratch.data());
  }

  double Loss() const {
    const LossStats s = Run(nullptr);
    return s.policy_loss + s.value_loss + s.entropy_loss;
  }
};

double AgreeingFraction(bool shared) {
  Fixture f(shared);
  std::vector<float> grads(f.model.num_params(), 0.0f);
  f.Run(&grads);
  int agree = 0;
  for (size_t k = 0; k < f.model.num_params(); ++k) {
    const float saved = f.model.params()[k];
    const float h = 2e-3f;
    f.model.params()[k] = saved + h;
    const double up = f.Loss();
    f.model.params()[k] = saved - h;
    const double down = f.Loss();
    f.model.params()[k] = saved;
    const double numeric = (up - down) / (2.0 * h);
    agree += std::abs(numeric - grads[k]) <= 1e-3 + 3e-2 * std::abs(numeric) ? 1 : 0;
  }
  return static_cast<double>(agree) / f.model.num_params();
}

TEST(PpoLossTest, GradientMatchesFiniteDifferences) {
  // a perturbation can cross a clip boundary; allow rare disagreements
  EXPECT_GE(AgreeingFraction(false), 0.98);
  EXPECT_GE(AgreeingFraction(true), 0.98);
}

TEST(PpoLossTest, SomeRatiosAreClipped) {
  Fixture f(false);
  const LossStats s = f.Run(nullptr);
  EXPECT_GT(s.clipped, 0.0);
  EXPECT_LT(s.clipped, 24.0);
  EXPECT_GT(s.kl, 0.0);
}

TEST(PpoLossTest, ChunksAddUpToTheWholeMinibatch) {
  Fixture f(true);
  std::vector<float> whole(f.model.num_params(), 0.0f);
  const LossStats all = f.Run(&whole);
  // the same minibatch in two chunks of 10 and 14 samples
  std::vector<float> parts(f.model.num_params(), 0.0f);
  double policy_loss = 0.0;
  for (auto [begin, size] : {std::pair{0, 10}, std::pair{10, 14}}) {
    ActorCriticWorkspace ws;
    ws.Resize(f.model, size);
    Matrix d_mean(2, size), d_value(1, size);
    const LossChunk chunk{f.obs.middleCols(begin, size),
                          f.actions.middleCols(begin, size),
                          std::span<const float>(f.old_log_prob).subspan(begin, size),
                          std::span<const float>(f.advantages).subspan(begin, size),
                          std::span<const float>(f.old_values).subspan(begin, size),
                          std::span<const float>(f.returns).subspan(begin, size)};
    policy_loss +=
        AddLossGradient(f.model, chunk, f.settings, ws, d_mean, d_value, parts.data()).policy_loss;
  }
  EXPECT_NEAR(policy_loss, all.policy_loss, 1e-5);
  for (size_t k = 0; k < whole.size(); ++k) EXPECT_NEAR(parts[k], whole[k], 1e-5f) << k;
}

}  // namespace
}  // namespace rewardc::rl
