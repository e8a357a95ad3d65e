// Learning smoke test for the arm: a short PPO run with a task's compiled
// manual reward beats the zero policy. The full acceptance (the paper's
// success rates) is scripts/reproduce-arm; this only shows that the env, the
// reward and the trainer fit together and that learning happens.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "base/rng.h"
#include "compiler/compile.h"
#include "rl/policy.h"
#include "rl/ppo.h"
#include "rl/ppo_settings.h"
#include "sim/arm/arm_env.h"
#include "tasks/task_spec.h"

namespace rewardc::sim::arm {
namespace {

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Mean return of one full episode per env from fixed starts, under the
// policy's mean action (policy == nullptr: every action 0).
double MeanEpisodeReward(const tasks::TaskSpec& spec, runtime::RewardFunction& reward,
                         const rl::Policy* policy) {
  constexpr int kEpisodes = 32;
  std::vector<std::string> errors;
  auto env = MakeArmEnv(spec, {.num_envs = kEpisodes}, &errors);
  env->Reset(2024);
  std::vector<float> actions(kEpisodes * kArmActDim, 0.0f);
  std::vector<double> r(kEpisodes);
  std::vector<uint8_t> running(kEpisodes, 1);
  rl::ActScratch scratch;
  double total = 0.0;
  for (int t = 0; t < env->max_episode_steps(); ++t) {
    if (policy != nullptr) rl::Act(*policy, env->policy_obs(), kEpisodes, actions, scratch);
    env->Step(actions);
    reward.Evaluate(env->observables(), r, {});
    for (int e = 0; e < kEpisodes; ++e) {
      if (!running[e]) continue;
      total += r[e];
      if (env->terminated()[e] || env->truncated()[e]) running[e] = 0;
    }
  }
  return total / kEpisodes;
}

TEST(ArmTraining, ShortCatchingTrainingBeatsTheZeroPolicy) {
  const tasks::LoadResult loaded = tasks::LoadTask("manipulator/ball_catching");
  ASSERT_TRUE(loaded.spec.has_value());
  const tasks::TaskSpec& spec = *loaded.spec;
  compiler::Compiled reward = compiler::Compile("manual.py", ReadText(spec.manual_reward), spec);
  ASSERT_NE(reward.program, nullptr);
  base::Expected<rl::TaskPpoSettings> settings = rl::ReadPpoConfig(spec);
  ASSERT_TRUE(settings.ok()) << settings.error();
  // a fifth of the task's own run: the arm learns to move the basket under
  // the ball, far from catching every throw
  rl::PpoConfig config = settings->config;
  config.total_steps = 150'000;
  config.num_threads = 2;
  std::vector<std::string> errors;
  auto env = MakeArmEnv(spec, {.num_envs = settings->num_envs, .num_threads = 2}, &errors);
  ASSERT_NE(env, nullptr);
  base::Rng rng(7);
  const base::Expected<rl::TrainResult> result = rl::Train(*env, *reward.program, config, rng);
  ASSERT_TRUE(result.ok()) << result.error();
  EXPECT_EQ(result->summary.nonfinite_rewards, 0);

  const double zero = MeanEpisodeReward(spec, *reward.program, nullptr);
  const double trained = MeanEpisodeReward(spec, *reward.program, &result->policy);
  // With the arm still, the ball falls past the basket and hits the ground
  // after about 35 steps (under 1 in reward); a policy that brings the
  // basket towards the ball keeps it in play longer and closer.
  RecordProperty("trained_episode_reward", std::to_string(trained));
  RecordProperty("zero_episode_reward", std::to_string(zero));
  EXPECT_GT(trained, 2.0 * zero) << "trained " << trained << ", zero " << zero;
}

}  // namespace
}  // namespace rewardc::sim::arm
