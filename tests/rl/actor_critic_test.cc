// Finite-difference checks of the hand-written backward pass.
#include "rl/actor_critic.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace rewardc::rl {
namespace {

// L = Σ wm ⊙ mean + Σ wv ⊙ value, a loss whose output gradients are wm, wv.
double Loss(const ActorCritic& model, const Matrix& obs, const Matrix& wm, const Matrix& wv,
            ActorCriticWorkspace& ws) {
  ActorCriticForward(model, obs, ws);
  return (ws.mean().cast<double>().array() * wm.cast<double>().array()).sum() +
         (ws.value().cast<double>().array() * wv.cast<double>().array()).sum();
}

// Fraction of parameters whose analytic and central-difference gradients agree.
double AgreeingFraction(Activation activation, bool shared, uint64_t seed, float h = 1e-2f) {
  base::Rng rng(seed);
  NetworkConfig net{.hidden = {7, 5}, .activation = activation, .shared = shared};
  ActorCritic model(4, 3, net);
  model.Initialize(rng);
  // larger random weights than the init, so every unit is exercised
  for (float& p : model.params()) p += static_cast<float>(0.3 * rng.Normal());
  const int batch = 6;
  Matrix obs(4, batch), wm(3, batch), wv(1, batch);
  for (int i = 0; i < obs.size(); ++i) obs.data()[i] = static_cast<float>(rng.Normal());
  for (int i = 0; i < wm.size(); ++i) wm.data()[i] = static_cast<float>(rng.Normal());
  for (int i = 0; i < wv.size(); ++i) wv.data()[i] = static_cast<float>(rng.Normal());
  ActorCriticWorkspace ws;
  ws.Resize(model, batch);

  std::vector<float> grads(model.num_params(), 0.0f);
  ActorCriticForward(model, obs, ws);
  ActorCriticBackward(model, obs, ws, wm, wv, grads.data());

  int agree = 0;
  int checked = 0;
  for (size_t k = 0; k < model.log_std_offset(); ++k) {
    const float saved = model.params()[k];
    model.params()[k] = saved + h;
    const double up = Loss(model, obs, wm, wv, ws);
    model.params()[k] = saved - h;
    const double down = Loss(model, obs, wm, wv, ws);
    model.params()[k] = saved;
    const double numeric = (up - down) / (2.0 * h);
    const double tolerance = 2e-3 + 2e-2 * std::abs(numeric);
    agree += std::abs(numeric - grads[k]) <= tolerance ? 1 : 0;
    ++checked;
  }
  return static_cast<double>(agree) / checked;
}

TEST(ActorCriticTest, GradientsMatchFiniteDifferencesTanhSeparate) {
  EXPECT_EQ(AgreeingFraction(Activation::kTanh, false, 1), 1.0);
}

TEST(ActorCriticTest, GradientsMatchFiniteDifferencesTanhShared) {
  EXPECT_EQ(AgreeingFraction(Activation::kTanh, true, 2), 1.0);
}

TEST(ActorCriticTest, GradientsMatchFiniteDifferencesEluShared) {
  // elu has a kink in its second derivative only, so differences stay accurate
  EXPECT_EQ(AgreeingFraction(Activation::kElu, true, 3), 1.0);
}

TEST(ActorCriticTest, GradientsMatchFiniteDifferencesRelu) {
  // a perturbation may cross a relu kink: a smaller step, and a rare disagreement allowed
  EXPECT_GE(AgreeingFraction(Activation::kRelu, false, 4, 1e-3f), 0.97);
  EXPECT_GE(AgreeingFraction(Activation::kRelu, true, 5, 1e-3f), 0.97);
}

TEST(ActorCriticTest, ParameterCountAndLayout) {
  ActorCritic separate(3, 1, NetworkConfig{.hidden = {64, 64}});
  // policy 3-64-64-1 and value 3-64-64-1, plus one log σ
  const size_t per_net = (3 * 64 + 64) + (64 * 64 + 64) + (64 + 1);
  EXPECT_EQ(separate.num_params(), 2 * per_net + 1);
  ActorCritic shared(3, 2, NetworkConfig{.hidden = {8}, .shared = true});
  EXPECT_EQ(shared.num_params(), (3 * 8 + 8) + (8 * 2 + 2) + (8 + 1) + 2u);
  EXPECT_EQ(shared.log_std_offset(), shared.num_params() - 2);
}

TEST(ActorCriticTest, InitialisationIsOrthogonalAndSeeded) {
  base::Rng a(7), b(7);
  ActorCritic m1(5, 2, NetworkConfig{.hidden = {16}});
  ActorCritic m2(5, 2, NetworkConfig{.hidden = {16}});
  m1.Initialize(a);
  m2.Initialize(b);
  EXPECT_EQ(m1.params(), m2.params());
  // first layer W (16 x 5) has orthonormal columns scaled by √2
  const DenseLayer& l = m1.policy_head().layers()[0];
  Eigen::Map<const Matrix> w(m1.params().data() + l.weight_offset, l.out, l.in);
  const Matrix gram = w.transpose() * w;
  EXPECT_TRUE(gram.isApprox(2.0f * Matrix::Identity(5, 5), 1e-4f));
}

// The shared log-density against the textbook normal density, per dimension.
TEST(ActorCriticTest, GaussianLogProbIsTheSumOfNormalLogDensities) {
  const double mean[3] = {0.5, -1.0, 2.0};
  const double log_std[3] = {-0.7, 0.0, 0.4};
  const double action[3] = {0.1, -0.2, 3.5};
  float z[3];
  double expected = 0.0;
  for (int j = 0; j < 3; ++j) {
    const double sigma = std::exp(log_std[j]);
    z[j] = static_cast<float>((action[j] - mean[j]) / sigma);
    const double d = action[j] - mean[j];
    expected += std::log(std::exp(-d * d / (2 * sigma * sigma)) /
                         (sigma * std::sqrt(2 * std::numbers::pi)));
  }
  const float sum_log_std = static_cast<float>(log_std[0] + log_std[1] + log_std[2]);
  EXPECT_NEAR(GaussianLogProb(z, sum_log_std), expected, 1e-5);
}

TEST(ActorCriticTest, ActivationNamesRoundTrip) {
  for (Activation a : {Activation::kTanh, Activation::kElu, Activation::kRelu}) {
    EXPECT_EQ(ParseActivation(ActivationName(a)), a);
  }
  EXPECT_FALSE(ParseActivation("sigmoid").has_value());
}

}  // namespace
}  // namespace rewardc::rl
