// The quadruped tasks' PPO settings, and a learning smoke test: a few
// seconds of training on the running task's manual reward already beat the
// limp robot and the standing one. (The full runs, to the paper's success
// rates, are scripts/reproduce's.)
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "bench/handwritten_rewards.h"
#include "rl/policy.h"
#include "rl/ppo.h"
#include "rl/ppo_settings.h"
#include "sim/quadruped/quadruped_controllers.h"
#include "sim/quadruped/quadruped_env.h"
#include "tasks/task_spec.h"

namespace rewardc::rl {
namespace {

namespace q = sim::quadruped;

TEST(ReadPpoConfig, ShippedQuadrupedSettingsAreValid) {
  for (const char* id :
       {"quadruped/velocity_tracking", "quadruped/running", "quadruped/walking_to_target"}) {
    const tasks::LoadResult loaded = tasks::LoadTask(id);
    ASSERT_TRUE(loaded.spec.has_value()) << id;
    EXPECT_FALSE(loaded.spec->ppo.empty()) << id << ": [ppo] is tuned, so it is not empty";
    const base::Expected<TaskPpoSettings> r = ReadPpoConfig(*loaded.spec);
    EXPECT_TRUE(r.ok()) << id << ": " << r.error();
  }
}

struct Outcome {
  double reward = 0.0;   // mean return per episode
  double forward = 0.0;  // mean forward speed over the steps run (m/s)
};

// Full episodes from fixed starts, one per env, under a policy: a trained
// one, or a scripted controller by name.
Outcome RunEpisodes(const tasks::TaskSpec& spec, const Policy* policy, const char* scripted) {
  constexpr int kEpisodes = 16;
  std::vector<std::string> errors;
  auto env = q::MakeQuadrupedEnv(spec, {.num_envs = kEpisodes, .num_threads = 2}, &errors);
  // a task of the registry: value() holds the reward
  auto reward = bench::MakeHandwrittenReward(spec.id, env->layout()).value();
  env->Reset(2024);
  std::vector<float> actions(kEpisodes * q::kActDim, 0.0f);
  std::vector<double> r(kEpisodes);
  std::vector<uint8_t> running(kEpisodes, 1);
  ActScratch scratch;
  Outcome out;
  int64_t steps = 0;
  for (int t = 0; t < env->max_episode_steps(); ++t) {
    if (policy != nullptr) {
      Act(*policy, env->policy_obs(), kEpisodes, actions, scratch);
    } else {
      env->ScriptedActions(scripted, actions);
    }
    env->Step(actions);
    reward->Evaluate(env->observables(), r, {});
    for (int e = 0; e < kEpisodes; ++e) {
      if (!running[e]) continue;
      out.reward += r[e];
      out.forward += env->linvel()[e * 3];
      ++steps;
      if (env->terminated()[e] || env->truncated()[e]) running[e] = 0;
    }
  }
  out.reward /= kEpisodes;
  out.forward /= static_cast<double>(steps);
  return out;
}

TEST(TrainTask, RunningPolicyBeatsTheLimpAndTheStandingRobot) {
  const tasks::LoadResult loaded = tasks::LoadTask("quadruped/running");
  ASSERT_TRUE(loaded.spec.has_value());
  const tasks::TaskSpec& spec = *loaded.spec;
  base::Expected<TaskPpoSettings> settings = ReadPpoConfig(spec);
  ASSERT_TRUE(settings.ok()) << settings.error();
  // a few seconds of the task's own settings: enough to stay up and start to
  // creep forward, far from a run at 2 m/s (60,000 samples were enough with
  // two physics steps of 1/120 s and ordinary contacts; at the shipped 1/60 s
  // with speculative contacts 60,000 and 120,000 left the policy short of
  // standing's reward, 59.1 and 52.7 against 60.0, and 200,000 beat it)
  PpoConfig config = settings->config;
  config.total_steps = 200'000;
  config.num_threads = 2;
  std::vector<std::string> errors;
  auto env = q::MakeQuadrupedEnv(spec, {.num_envs = settings->num_envs, .num_threads = 2}, &errors);
  ASSERT_NE(env, nullptr);
  auto made = bench::MakeHandwrittenReward(spec.id, env->layout());
  ASSERT_TRUE(made) << made.error();
  auto reward = std::move(made).value();
  base::Rng rng(7);
  const base::Expected<TrainResult> result = Train(*env, *reward, config, rng);
  ASSERT_TRUE(result.ok()) << result.error();
  EXPECT_EQ(result->summary.nonfinite_rewards, 0);

  const Outcome zero = RunEpisodes(spec, nullptr, "scripted:zero");
  const Outcome stand = RunEpisodes(spec, nullptr, "scripted:stand");
  const Outcome trained = RunEpisodes(spec, &result->policy, nullptr);
  RecordProperty("trained_episode_reward", std::to_string(trained.reward));
  RecordProperty("trained_forward_speed", std::to_string(trained.forward));
  // The limp robot falls within a fraction of a second (a few reward);
  // standing earns 0.2 a step for 5 s (60) without moving. The trained policy
  // earns more than either, so it has learnt to stay up and to move forward
  // (its speed here is a few cm/s: speed is what the full run learns).
  EXPECT_GT(trained.reward, 3.0 * zero.reward) << trained.reward << " vs " << zero.reward;
  EXPECT_GT(trained.reward, stand.reward) << trained.reward << " vs " << stand.reward;
  EXPECT_GT(trained.forward, stand.forward) << trained.forward << " vs " << stand.forward;
}

}  // namespace
}  // namespace rewardc::rl
