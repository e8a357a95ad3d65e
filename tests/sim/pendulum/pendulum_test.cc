#include "sim/pendulum/pendulum.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace rewardc::sim {
namespace {

TEST(PendulumTest, OneStepMatchesGymDynamics) {
  PendulumEnv env(PendulumOptions{.num_envs = 1});
  env.SetState(0, 1.0, 0.5);
  const std::vector<float> action = {0.5f};  // torque 1
  env.Step(action);
  const double thdot = 0.5 + (3.0 * 10.0 / 2.0 * std::sin(1.0) + 3.0 * 1.0) * 0.05;
  const double th = 1.0 + thdot * 0.05;
  const auto obs = env.policy_obs();
  EXPECT_NEAR(obs[0], std::cos(th), 1e-6);
  EXPECT_NEAR(obs[1], std::sin(th), 1e-6);
  EXPECT_NEAR(obs[2], thdot, 1e-6);
  // gym timing: the observables describe the state the torque was applied in
  const auto& o = env.observables();
  EXPECT_DOUBLE_EQ(o.Component(env.theta_field(), 0)[0], 1.0);
  EXPECT_DOUBLE_EQ(o.Component(env.theta_dot_field(), 0)[0], 0.5);
  EXPECT_DOUBLE_EQ(o.Component(env.action_field(), 0)[0], 1.0);
}

TEST(PendulumTest, PostStepTimingAndLimits) {
  PendulumEnv env(PendulumOptions{.num_envs = 1, .gym_timing = false});
  env.SetState(0, 0.0, 7.9);
  const std::vector<float> action = {5.0f};  // clamped to 1, torque 2
  env.Step(action);
  const auto& o = env.observables();
  EXPECT_DOUBLE_EQ(o.Component(env.theta_dot_field(), 0)[0], 8.0);  // speed limit
  EXPECT_DOUBLE_EQ(o.Component(env.theta_field(), 0)[0], 0.4);
  EXPECT_DOUBLE_EQ(o.Component(env.action_field(), 0)[0], 2.0);
}

TEST(PendulumTest, ResetRangesAndPerEnvSeeding) {
  PendulumEnv small(PendulumOptions{.num_envs = 1});
  PendulumEnv big(PendulumOptions{.num_envs = 64});
  small.Reset(7);
  big.Reset(7);
  // env 0 depends only on (seed, 0), not on the batch size
  EXPECT_EQ(small.policy_obs()[0], big.policy_obs()[0]);
  EXPECT_EQ(small.policy_obs()[2], big.policy_obs()[2]);
  const auto& o = big.observables();
  for (int e = 0; e < 64; ++e) {
    EXPECT_LE(std::abs(o.Component(big.theta_field(), 0)[e]), std::numbers::pi);
    EXPECT_LE(std::abs(o.Component(big.theta_dot_field(), 0)[e]), 1.0);
  }
  big.Reset(8);
  EXPECT_NE(small.policy_obs()[0], big.policy_obs()[0]);
}

TEST(PendulumTest, TimesOutAfter200StepsAndNeverTerminates) {
  PendulumEnv env(PendulumOptions{.num_envs = 2});
  env.Reset(1);
  const std::vector<float> actions = {0.0f, 0.0f};
  for (int t = 1; t <= 200; ++t) {
    env.Step(actions);
    EXPECT_EQ(env.terminated()[0], 0);
    EXPECT_EQ(env.truncated()[0], t == 200 ? 1 : 0);
    EXPECT_EQ(env.episode_step()[1], t);
    env.ResetDone();
  }
  EXPECT_EQ(env.episode_step()[0], 0);  // reset after the time-out
}

TEST(PendulumTest, WrapAngleMatchesPythonModulo) {
  EXPECT_NEAR(WrapAngle(0.5), 0.5, 1e-12);
  EXPECT_NEAR(WrapAngle(2 * std::numbers::pi + 0.5), 0.5, 1e-12);
  EXPECT_NEAR(WrapAngle(-2 * std::numbers::pi - 0.5), -0.5, 1e-12);
  EXPECT_NEAR(WrapAngle(std::numbers::pi), -std::numbers::pi, 1e-12);
}

TEST(PendulumTest, GymRewardAndComponents) {
  PendulumEnv env(PendulumOptions{.num_envs = 2});
  env.SetState(0, 0.5, 2.0);
  env.SetState(1, 0.0, 0.0);
  const std::vector<float> actions = {1.0f, 0.0f};
  env.Step(actions);
  PendulumGymReward reward(env.layout());
  std::vector<double> r(2), c(6);
  reward.Evaluate(env.observables(), r, c);
  EXPECT_NEAR(r[0], -(0.25 + 0.1 * 4.0 + 0.001 * 4.0), 1e-12);
  EXPECT_NEAR(r[1], 0.0, 1e-12);
  EXPECT_NEAR(c[0], -0.25, 1e-12);   // angle, env 0
  EXPECT_NEAR(c[2], -0.4, 1e-12);    // velocity, env 0
  EXPECT_NEAR(c[4], -0.004, 1e-12);  // effort, env 0
  ASSERT_EQ(reward.component_names().size(), 3u);
}

}  // namespace
}  // namespace rewardc::sim
