#include "rl/ppo_settings.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "bench/handwritten_rewards.h"
#include "rl/policy.h"
#include "sim/quadcopter/quadcopter_env.h"

namespace rewardc::rl {
namespace {

using tasks::Value;
using tasks::ValueMap;

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(SetPpoField, AppliesEachKindOfField) {
  TaskPpoSettings s;
  EXPECT_TRUE(SetPpoField("rollout_steps", Value{16.0}, &s).ok());
  EXPECT_TRUE(SetPpoField("total_steps", Value{3e6}, &s).ok());
  EXPECT_TRUE(SetPpoField("learning_rate", Value{5e-4}, &s).ok());
  EXPECT_TRUE(SetPpoField("kl_adaptive_lr", Value{false}, &s).ok());
  EXPECT_TRUE(SetPpoField("anneal_lr", ParsePpoValueText("true"), &s).ok());
  EXPECT_TRUE(SetPpoField("hidden", Value{std::vector<double>{128, 64}}, &s).ok());
  EXPECT_TRUE(SetPpoField("activation", Value{std::string("elu")}, &s).ok());
  EXPECT_TRUE(SetPpoField("initial_log_std", Value{-0.5}, &s).ok());
  EXPECT_TRUE(SetPpoField("tail_fraction", Value{0.3}, &s).ok());
  EXPECT_TRUE(SetPpoField("num_envs", Value{128.0}, &s).ok());
  EXPECT_EQ(s.config.rollout_steps, 16);
  EXPECT_EQ(s.config.total_steps, 3'000'000);
  EXPECT_DOUBLE_EQ(s.config.learning_rate, 5e-4);
  EXPECT_FALSE(s.config.kl_adaptive_lr);
  EXPECT_TRUE(s.config.anneal_lr);
  EXPECT_EQ(s.config.network.hidden, (std::vector<int>{128, 64}));
  EXPECT_EQ(s.config.network.activation, Activation::kElu);
  EXPECT_FLOAT_EQ(s.config.network.initial_log_std, -0.5f);
  EXPECT_DOUBLE_EQ(s.config.convergence.tail_fraction, 0.3);
  EXPECT_EQ(s.num_envs, 128);
}

TEST(SetPpoField, UnknownKeyIsAnError) {
  TaskPpoSettings s;
  const std::string error = SetPpoField("learning_rat", Value{1e-3}, &s).message();
  EXPECT_TRUE(Contains(error, "unknown")) << error;
  EXPECT_TRUE(Contains(error, "`learning_rat`")) << error;
}

TEST(SetPpoField, TypeErrorsNameTheKeyAndLeaveTheField) {
  TaskPpoSettings s;
  const PpoConfig defaults;
  struct Case {
    const char* key;
    Value value;
    const char* expect;  // part of the message
  };
  const std::vector<Case> cases = {
      {"rollout_steps", Value{std::string("16")}, "must be a number"},
      {"rollout_steps", Value{16.5}, "whole number"},
      {"total_steps", Value{std::nan("")}, "whole number"},
      {"num_envs", Value{1e12}, "whole number"},
      {"gamma", Value{true}, "must be a number"},
      {"kl_adaptive_lr", Value{1.0}, "must be a boolean"},
      {"anneal_lr", Value{1.0}, "must be a boolean"},
      {"anneal_lr", ParsePpoValueText("linear"), "must be a boolean"},
      {"hidden", Value{64.0}, "list of layer widths"},
      {"hidden", Value{std::vector<double>{64, 0.5}}, "whole numbers"},
      {"activation", Value{1.0}, "must be a string"},
      {"activation", Value{std::string("sigmoid")}, "unknown activation"},
  };
  for (const Case& c : cases) {
    const std::string error = SetPpoField(c.key, c.value, &s).message();
    EXPECT_TRUE(Contains(error, std::string("`") + c.key + "`")) << c.key << ": " << error;
    EXPECT_TRUE(Contains(error, c.expect)) << c.key << ": " << error;
  }
  EXPECT_EQ(s.config.rollout_steps, defaults.rollout_steps);
  EXPECT_EQ(s.config.network.hidden, defaults.network.hidden);
  EXPECT_EQ(s.config.kl_adaptive_lr, defaults.kl_adaptive_lr);
  EXPECT_EQ(s.config.anneal_lr, defaults.anneal_lr);
  EXPECT_FALSE(defaults.anneal_lr);  // off unless a task asks for it
}

TEST(ApplyPpoValues, StopsAtTheFirstError) {
  TaskPpoSettings s;
  const ValueMap values = {{"gamma", Value{0.95}}, {"nonsense", Value{1.0}}};
  EXPECT_TRUE(Contains(ApplyPpoValues(values, &s).message(), "`nonsense`"));
}

TEST(PpoValues, RoundTripsThroughApply) {
  TaskPpoSettings s;
  s.num_envs = 64;
  s.config.gamma = 0.97;
  s.config.network.hidden = {32, 16, 8};
  s.config.network.activation = Activation::kRelu;
  s.config.clip_values = false;
  const ValueMap values = PpoValues(s);
  EXPECT_EQ(values.size(), PpoFieldNames().size());
  TaskPpoSettings back;
  ASSERT_TRUE(ApplyPpoValues(values, &back).ok());
  EXPECT_EQ(PpoValues(back), values);
  EXPECT_EQ(back.num_envs, 64);
  EXPECT_EQ(back.config.network.hidden, (std::vector<int>{32, 16, 8}));
}

TEST(ReadPpoConfig, EmptySectionGivesTheDefaults) {
  tasks::TaskSpec spec;
  const base::Expected<TaskPpoSettings> r = ReadPpoConfig(spec);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->config.rollout_steps, PpoConfig{}.rollout_steps);
  EXPECT_EQ(r->num_envs, TaskPpoSettings{}.num_envs);
}

TEST(ReadPpoConfig, ValidatesAndNamesTheFile) {
  tasks::TaskSpec spec;
  spec.path = "tasks/x/y.toml";
  spec.ppo = {{"num_envs", Value{10.0}},
              {"rollout_steps", Value{3.0}},
              {"mini_batches", Value{4.0}}};  // 30 samples do not split into 4
  base::Expected<TaskPpoSettings> r = ReadPpoConfig(spec);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.error(), "tasks/x/y.toml")) << r.error();
  EXPECT_TRUE(Contains(r.error(), "`mini_batches`")) << r.error();

  spec.ppo = {{"num_envs", Value{0.0}}};
  r = ReadPpoConfig(spec);
  ASSERT_FALSE(r);
  EXPECT_TRUE(Contains(r.error(), "`num_envs`")) << r.error();

  spec.ppo = {{"gamma", Value{2.0}}};
  r = ReadPpoConfig(spec);
  ASSERT_FALSE(r);
  EXPECT_TRUE(Contains(r.error(), "`gamma`")) << r.error();
}

TEST(ReadPpoConfig, ShippedQuadcopterSettingsAreValid) {
  for (const char* id :
       {"quadcopter/hovering", "quadcopter/wind_field", "quadcopter/velocity_tracking"}) {
    const tasks::LoadResult loaded = tasks::LoadTask(id);
    ASSERT_TRUE(loaded.spec.has_value()) << id;
    EXPECT_FALSE(loaded.spec->ppo.empty()) << id << ": [ppo] is tuned, so it is not empty";
    const base::Expected<TaskPpoSettings> r = ReadPpoConfig(*loaded.spec);
    EXPECT_TRUE(r.ok()) << id << ": " << r.error();
  }
}

TEST(ParsePpoValueText, ReadsEachKind) {
  EXPECT_EQ(ParsePpoValueText("true"), Value{true});
  EXPECT_EQ(ParsePpoValueText("false"), Value{false});
  EXPECT_EQ(ParsePpoValueText("1e-3"), Value{1e-3});
  EXPECT_EQ(ParsePpoValueText(" 256 "), Value{256.0});
  EXPECT_EQ(ParsePpoValueText("[64, 64]"), (Value{std::vector<double>{64, 64}}));
  EXPECT_EQ(ParsePpoValueText("[]"), (Value{std::vector<double>{}}));
  EXPECT_EQ(ParsePpoValueText("tanh"), Value{std::string("tanh")});
  EXPECT_EQ(ParsePpoValueText("[64, x]"), Value{std::string("[64, x]")});
}

// --- learning smoke test ------------------------------------------------

// The hand-written hovering reward at one state, against its Python formula.
TEST(HandwrittenHoveringReward, MatchesTheManualFormula) {
  const tasks::LoadResult loaded = tasks::LoadTask("quadcopter/hovering");
  ASSERT_TRUE(loaded.spec.has_value());
  std::vector<std::string> errors;
  auto env = sim::MakeQuadcopterEnv(*loaded.spec, {.num_envs = 1}, &errors);
  ASSERT_NE(env, nullptr);
  auto made = bench::MakeHandwrittenReward("quadcopter/hovering", env->layout());
  ASSERT_TRUE(made) << made.error();
  auto reward = std::move(made).value();
  runtime::ObsBatch obs(&env->layout(), 1);
  const auto set = [&](const char* name, std::vector<double> v) {
    obs.SetEnv(*env->layout().Find(name), 0, v);
  };
  set("copter_pos", {0.0, 0.0, 1.0});
  set("copter_rot", {1.0, 0.0, 0.0, 0.0});
  set("target_pos", {3.0, 4.0, 1.0});  // distance 5
  set("copter_angvels", {1.0, -2.0, 0.5});
  set("actions", {0.5, -0.5, 1.0, 0.0});
  set("copter_linvels", {0.0, 0.0, 0.0});
  std::vector<double> r(1);
  std::vector<double> components(reward->component_names().size());
  reward->Evaluate(obs, r, components);
  // 5/(1+5) + 1 - 0.2 * 3.5 - 0.1 * (1 - 2/2)
  EXPECT_NEAR(r[0], 5.0 / 6.0 + 1.0 - 0.7 - 0.0, 1e-12);
  EXPECT_EQ(reward->component_names(),
            (std::vector<std::string>{"distance_reward", "height_reward", "angular_penalty",
                                      "action_penalty"}));
  EXPECT_NEAR(components[2], -0.7, 1e-12);
}

// Mean return of full episodes (one per env, from fixed starts) under a
// deterministic policy; policy == nullptr flies every rotor at action 0.
double MeanEpisodeReward(const tasks::TaskSpec& spec, const Policy* policy) {
  constexpr int kEpisodes = 32;
  std::vector<std::string> errors;
  auto env = sim::MakeQuadcopterEnv(spec, {.num_envs = kEpisodes}, &errors);
  // a task of the registry: value() holds the reward
  auto reward = bench::MakeHandwrittenReward(spec.id, env->layout()).value();
  env->Reset(2024);
  std::vector<float> actions(kEpisodes * sim::kQuadcopterActDim, 0.0f);
  std::vector<double> r(kEpisodes);
  std::vector<uint8_t> running(kEpisodes, 1);
  ActScratch scratch;
  double total = 0.0;
  for (int t = 0; t < env->max_episode_steps(); ++t) {
    if (policy != nullptr) Act(*policy, env->policy_obs(), kEpisodes, actions, scratch);
    env->Step(actions);
    reward->Evaluate(env->observables(), r, {});
    for (int e = 0; e < kEpisodes; ++e) {
      if (!running[e]) continue;
      total += r[e];
      if (env->terminated()[e] || env->truncated()[e]) running[e] = 0;
    }
  }
  return total / kEpisodes;
}

TEST(TaskPpoSettings, HoveringPolicyBeatsTheZeroPolicy) {
  const tasks::LoadResult loaded = tasks::LoadTask("quadcopter/hovering");
  ASSERT_TRUE(loaded.spec.has_value());
  const tasks::TaskSpec& spec = *loaded.spec;
  base::Expected<TaskPpoSettings> settings = ReadPpoConfig(spec);
  ASSERT_TRUE(settings.ok()) << settings.error();
  // a few seconds of the task's own settings: enough to learn to stay up
  // and drift towards the target, far from the full run
  PpoConfig config = settings->config;
  config.total_steps = 300'000;
  config.num_threads = 2;
  std::vector<std::string> errors;
  auto env =
      sim::MakeQuadcopterEnv(spec, {.num_envs = settings->num_envs, .num_threads = 2}, &errors);
  ASSERT_NE(env, nullptr);
  auto made = bench::MakeHandwrittenReward(spec.id, env->layout());
  ASSERT_TRUE(made) << made.error();
  auto reward = std::move(made).value();
  base::Rng rng(7);
  const base::Expected<TrainResult> result = Train(*env, *reward, config, rng);
  ASSERT_TRUE(result.ok()) << result.error();
  EXPECT_EQ(result->summary.nonfinite_rewards, 0);

  const double zero = MeanEpisodeReward(spec, nullptr);
  const double trained = MeanEpisodeReward(spec, &result->policy);
  // The zero policy sinks out of the safe box within about a second
  // (a few hundred reward); a policy that stays up for the whole 7 s earns
  // well over a thousand. A factor of three leaves room for noise.
  RecordProperty("trained_episode_reward", std::to_string(trained));
  RecordProperty("zero_episode_reward", std::to_string(zero));
  EXPECT_GT(trained, 3.0 * zero) << "trained " << trained << ", zero " << zero;
}

}  // namespace
}  // namespace rewardc::rl
