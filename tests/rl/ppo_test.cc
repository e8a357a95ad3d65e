#include "rl/ppo.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "rl/policy_file.h"
#include "sim/pendulum/pendulum.h"

namespace rewardc::rl {
namespace {

// A small, fast configuration for the pendulum.
PpoConfig PendulumConfig(int64_t total_steps) {
  PpoConfig c;
  c.total_steps = total_steps;
  c.rollout_steps = 64;
  c.gamma = 0.95;
  c.learning_epochs = 4;
  c.mini_batches = 4;
  c.learning_rate = 1e-3;
  c.kl_threshold = 0.016;
  c.value_loss_scale = 1.0;
  c.reward_scale = 0.1;
  c.network.hidden = {32, 32};
  c.grad_chunk_size = 64;
  return c;
}

// Mean return of the deterministic policy over episodes from fixed starts.
double EvaluateReturn(const Policy& policy, int episodes) {
  sim::PendulumEnv env(sim::PendulumOptions{.num_envs = episodes});
  sim::PendulumGymReward reward(env.layout());
  env.Reset(12345);
  std::vector<float> actions(episodes);
  std::vector<double> r(episodes);
  double total = 0.0;
  ActScratch scratch;
  for (int t = 0; t < env.max_episode_steps(); ++t) {
    Act(policy, env.policy_obs(), episodes, actions, scratch);
    env.Step(actions);
    reward.Evaluate(env.observables(), r, {});
    for (double v : r) total += v;
  }
  return total / episodes;
}

TEST(PpoTest, ValidatorNamesTheBadField) {
  EXPECT_TRUE(ValidatePpoConfig(PpoConfig{}).ok());
  PpoConfig c;
  c.gamma = 1.5;
  EXPECT_NE(ValidatePpoConfig(c).message().find("`gamma`"), std::string::npos);
  c = PpoConfig{};
  c.learning_rate = 0.0;
  EXPECT_NE(ValidatePpoConfig(c).message().find("`learning_rate`"), std::string::npos);
  c = PpoConfig{};
  c.mini_batches = 3;
  EXPECT_TRUE(ValidatePpoConfig(c).ok());
  EXPECT_NE(ValidatePpoConfig(c, 4).message().find("`mini_batches`"),
            std::string::npos);  // 3 ∤ 128
  c = PpoConfig{};
  c.network.activation = Activation::kIdentity;
  EXPECT_NE(ValidatePpoConfig(c).message().find("activation"), std::string::npos);
  c = PpoConfig{};
  c.reward_scale = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(ValidatePpoConfig(c).message().find("`reward_scale`"), std::string::npos);
}

TEST(PpoTest, TrainReturnsTheValidationError) {
  sim::PendulumEnv env(sim::PendulumOptions{.num_envs = 3});
  sim::PendulumGymReward reward(env.layout());
  PpoConfig c = PendulumConfig(1000);
  c.mini_batches = 5;  // 64 * 3 = 192 is not a multiple of 5
  base::Rng rng(1);
  const base::Expected<TrainResult> result = Train(env, reward, c, rng);
  EXPECT_FALSE(result.ok());
  EXPECT_NE(result.error().find("`mini_batches`"), std::string::npos);
}

base::Expected<TrainResult> ShortRun(int threads, bool shared, bool anneal = false) {
  sim::PendulumEnv env(sim::PendulumOptions{.num_envs = 4});
  sim::PendulumGymReward reward(env.layout());
  PpoConfig c = PendulumConfig(4 * 64 * 4);  // 4 iterations
  c.num_threads = threads;
  c.anneal_lr = anneal;
  c.grad_chunk_size = 16;  // 64-sample minibatches in 4 chunks
  c.network.shared = shared;
  c.entropy_loss_scale = 0.001;
  base::Rng rng(99);
  return Train(env, reward, c, rng);
}

TEST(PpoTest, BitIdenticalAcrossThreadCounts) {
  for (bool shared : {false, true}) {
    const base::Expected<TrainResult> one = ShortRun(1, shared);
    const base::Expected<TrainResult> two = ShortRun(2, shared);
    ASSERT_TRUE(one.ok()) << one.error();
    ASSERT_TRUE(two.ok()) << two.error();
    EXPECT_EQ(one->policy.model.params(), two->policy.model.params());
    EXPECT_EQ(SerializePolicy(one->policy), SerializePolicy(two->policy));
    ASSERT_EQ(one->curve.rows.size(), two->curve.rows.size());
    for (size_t i = 0; i < one->curve.rows.size(); ++i) {
      EXPECT_EQ(one->curve.rows[i].components, two->curve.rows[i].components);
    }
    // and training changed the parameters at all
    base::Rng rng(99);
    ActorCritic fresh(3, 1, one->policy.model.config());
    fresh.Initialize(rng);
    EXPECT_NE(fresh.params(), one->policy.model.params());
  }
}

TEST(PpoTest, AnnealedRunsAreBitIdenticalAcrossThreadCounts) {
  const base::Expected<TrainResult> one = ShortRun(1, false, true);
  const base::Expected<TrainResult> two = ShortRun(2, false, true);
  ASSERT_TRUE(one.ok()) << one.error();
  ASSERT_TRUE(two.ok()) << two.error();
  EXPECT_EQ(SerializePolicy(one->policy), SerializePolicy(two->policy));
}

// With the KL rule, annealing shrinks its KL target: towards the end of the
// run the rule keeps lowering the rate that the unannealed run holds.
TEST(PpoTest, AnnealedKlTargetLowersTheAdaptiveRate) {
  const auto final_rate = [](bool anneal) {
    sim::PendulumEnv env(sim::PendulumOptions{.num_envs = 2});
    sim::PendulumGymReward reward(env.layout());
    PpoConfig c = PendulumConfig(2 * 64 * 40);  // 40 iterations
    c.anneal_lr = anneal;
    base::Rng rng(7);
    const base::Expected<TrainResult> r = Train(env, reward, c, rng);
    EXPECT_TRUE(r.ok()) << r.error();
    return r.ok() ? r->summary.final_learning_rate : 0.0;
  };
  const double plain = final_rate(false);
  const double annealed = final_rate(true);
  EXPECT_LT(annealed, plain / 2) << plain;
}

TEST(PpoTest, AnnealFactorDecaysLinearlyToTheLastUpdate) {
  PpoConfig c;
  EXPECT_DOUBLE_EQ(AnnealFactor(c, 0, 4), 1.0);  // off by default
  EXPECT_DOUBLE_EQ(AnnealFactor(c, 3, 4), 1.0);
  c.anneal_lr = true;
  const std::vector<double> expected = {1.0, 0.75, 0.5, 0.25};
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(AnnealFactor(c, i, 4), expected[i]) << i;
  EXPECT_DOUBLE_EQ(AnnealFactor(c, 0, 1), 1.0);                 // a one-update run is not annealed
  EXPECT_NEAR(AnnealFactor(c, 1464, 1465), 1.0 / 1465, 1e-15);  // the last update keeps a step
}

// Without the KL rule the rate itself follows the factor: the last of 10
// updates steps at a tenth of the rate.
TEST(PpoTest, AnnealedRateWithoutTheKlRuleEndsAtItsLastFactor) {
  sim::PendulumEnv env(sim::PendulumOptions{.num_envs = 2});
  sim::PendulumGymReward reward(env.layout());
  PpoConfig c = PendulumConfig(2 * 64 * 10);  // 10 iterations
  c.kl_adaptive_lr = false;
  std::vector<double> rates;
  const auto record = [&](const TrainProgress& p) { rates.push_back(p.learning_rate); };
  base::Rng rng(5);
  base::Expected<TrainResult> constant = Train(env, reward, c, rng, record);
  ASSERT_TRUE(constant.ok()) << constant.error();
  EXPECT_DOUBLE_EQ(constant->summary.final_learning_rate, 1e-3);
  c.anneal_lr = true;
  rates.clear();
  base::Rng rng2(5);
  base::Expected<TrainResult> annealed = Train(env, reward, c, rng2, record);
  ASSERT_TRUE(annealed.ok()) << annealed.error();
  ASSERT_EQ(rates.size(), 10u);
  for (int i = 0; i < 10; ++i) EXPECT_DOUBLE_EQ(rates[i], 1e-3 * (1.0 - i / 10.0)) << i;
  EXPECT_DOUBLE_EQ(annealed->summary.final_learning_rate, 1e-4);
}

TEST(PpoTest, SummaryAndCurveDescribeTheRun) {
  sim::PendulumEnv env(sim::PendulumOptions{.num_envs = 2});
  sim::PendulumGymReward reward(env.layout());
  PpoConfig c = PendulumConfig(2 * 64 * 10);  // 10 iterations, 1280 steps
  int calls = 0;
  int64_t last_step = 0;
  base::Rng rng(5);
  const base::Expected<TrainResult> result =
      Train(env, reward, c, rng, [&](const TrainProgress& p) {
        ++calls;
        EXPECT_GT(p.step, last_step);
        last_step = p.step;
        EXPECT_EQ(p.iterations, 10);
      });
  ASSERT_TRUE(result.ok()) << result.error();
  EXPECT_EQ(calls, 10);
  const TrainSummary& s = result->summary;
  EXPECT_EQ(s.total_steps, 1280);
  EXPECT_EQ(s.iterations, 10);
  EXPECT_EQ(s.episodes, 6);  // 2 envs x 3 complete 200-step episodes in 640 steps each
  EXPECT_DOUBLE_EQ(s.mean_episode_length, 200.0);
  ASSERT_EQ(s.component_names.size(), 3u);
  // the components add up to the per-step reward; the reward is negative
  double per_step = 0.0;
  for (double v : s.component_means) per_step += v;
  EXPECT_LT(per_step, 0.0);
  ASSERT_EQ(result->curve.rows.size(), 10u);
  EXPECT_TRUE(std::isnan(result->curve.rows[0].episode_reward));  // no episode ended yet
  EXPECT_FALSE(std::isnan(result->curve.rows[9].episode_reward));
  EXPECT_EQ(s.nonfinite_rewards, 0);
  EXPECT_EQ(s.skipped_updates, 0);
  EXPECT_GT(s.final_learning_rate, 0.0);
  // per episode: the components of the episodes that ended add up to their return
  for (const CurveRow& row : result->curve.rows) {
    ASSERT_EQ(row.episode_components.size(), 3u);
    if (std::isnan(row.episode_reward)) {
      EXPECT_TRUE(std::isnan(row.episode_components[0]));
      continue;
    }
    double sum = 0.0;
    for (double v : row.episode_components) sum += v;
    EXPECT_NEAR(sum, row.episode_reward, 1e-9 * std::abs(row.episode_reward));
  }
  ASSERT_EQ(s.component_episode_means.size(), 3u);
  double per_episode = 0.0;
  for (double v : s.component_episode_means) per_episode += v;
  EXPECT_NEAR(per_episode, s.mean_episode_reward, 1e-9 * std::abs(s.mean_episode_reward));
  // checkpoints over the whole run, the last at its end
  ASSERT_EQ(s.checkpoints.size(), 10u);
  EXPECT_EQ(s.checkpoints.back().step, 1280);
  EXPECT_TRUE(std::isnan(s.checkpoints.back().success_rate));  // no quick evaluations here
}

// Not finite rewards are counted and replaced, and training goes on.
class NanReward final : public runtime::RewardFunction {
 public:
  const std::vector<std::string>& component_names() const override { return names_; }
  void Evaluate(const runtime::ObsBatch& obs, std::span<double> rewards,
                std::span<double>) override {
    for (int e = 0; e < obs.size(); ++e) rewards[e] = e == 0 ? std::nan("") : -1.0;
  }

 private:
  std::vector<std::string> names_;
};

TEST(PpoTest, NonFiniteRewardsAreCounted) {
  sim::PendulumEnv env(sim::PendulumOptions{.num_envs = 2});
  NanReward reward;
  base::Rng rng(5);
  const base::Expected<TrainResult> result = Train(env, reward, PendulumConfig(256), rng);
  ASSERT_TRUE(result.ok()) << result.error();
  EXPECT_EQ(result->summary.nonfinite_rewards, 128);  // env 0 on each of 2 x 64 steps
  for (float p : result->policy.model.params()) ASSERT_TRUE(std::isfinite(p));
}

TEST(PpoTest, PendulumLearnsInAShortRun) {
  // untrained policy against a policy trained for 60k steps, on the same starts;
  // the settings of bench/pendulum_reproduce.cc
  sim::PendulumEnv env(sim::PendulumOptions{.num_envs = 8});
  sim::PendulumGymReward reward(env.layout());
  PpoConfig c = PendulumConfig(60'000);
  c.rollout_steps = 128;
  c.mini_batches = 8;
  c.kl_adaptive_lr = false;
  c.grad_chunk_size = 128;
  c.network.hidden = {64, 64};
  base::Rng rng(2024);
  const base::Expected<TrainResult> trained = Train(env, reward, c, rng);
  ASSERT_TRUE(trained.ok()) << trained.error();
  base::Rng fresh_rng(2024);
  Policy untrained;
  untrained.model = ActorCritic(3, 1, c.network);
  untrained.model.Initialize(fresh_rng);
  untrained.obs_normalizer = RunningNormalizer(3);
  untrained.value_normalizer = RunningNormalizer(1);
  const double before = EvaluateReturn(untrained, 32);
  const double after = EvaluateReturn(trained->policy, 32);
  // a random-ish policy scores about -1200; learning must clearly beat it
  EXPECT_GT(after, before + 300.0) << "before " << before << " after " << after;
}

}  // namespace
}  // namespace rewardc::rl
