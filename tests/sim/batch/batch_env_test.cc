// The shared batch plumbing (sim/batch_env.h) through a fake robot: a point
// on a line that moves by its action plus noise from its env's generator.
#include <gtest/gtest.h>

#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "base/rng.h"
#include "sim/batch_env.h"

namespace rewardc::sim {
namespace {

// Env i starts at x0 ~ U(-1, 1) from its generator; a step moves x by the
// action plus noise * N(0, 1) from the same generator; the episode fails
// once |x| exceeds kLimit. Observation: (x, x0). Observable "x" (1), and a
// "x0" one (1) when declared.
class PointEnv final : public BatchEnv {
 public:
  static constexpr double kLimit = 2.0;

  PointEnv(int num_envs, int threads, int max_steps, double noise, bool declare_x0 = true)
      : BatchEnv({.num_envs = num_envs,
                  .num_threads = threads,
                  .obs_dim = 2,
                  .act_dim = 1,
                  .control_dt = 0.05,
                  .max_episode_steps = max_steps}),
        noise_(noise) {
    off_x_ = AddObservable("x", 1);
    if (declare_x0) off_x0_ = AddObservable("x0", 1);
    AllocateObservables();
    x_.assign(this->num_envs(), 0.0);
    x0_.assign(this->num_envs(), 0.0);
    resets_.assign(this->num_envs(), 0);
    Reset(0);
  }
  ~PointEnv() override { StopWorkers(); }

  std::vector<std::string> ScriptedPolicyNames() const override { return {"scripted:still"}; }
  bool ScriptedActions(std::string_view name, std::span<float> actions) const override {
    return RunScripted(name == "scripted:still" ? &Still : nullptr, *this, actions);
  }

  double x(int i) const { return x_[i]; }
  double x0(int i) const { return x0_[i]; }
  int resets(int i) const { return resets_[i]; }

 private:
  static void Still(const PointEnv& /*env*/, std::span<float> actions) {
    for (float& a : actions) a = 0.0f;
  }

  void ResetEnv(int i) override {
    x0_[i] = rng(i).Uniform(-1.0, 1.0);
    x_[i] = x0_[i];
    ++resets_[i];
    Write(i);
  }
  bool StepEnv(int i, const float* action) override {
    x_[i] += action[0] + (noise_ > 0.0 ? noise_ * rng(i).Normal() : 0.0);
    Write(i);
    return !(std::abs(x_[i]) <= kLimit);
  }
  void Write(int i) {
    float* o = policy_obs_row(i);
    o[0] = static_cast<float>(x_[i]);
    o[1] = static_cast<float>(x0_[i]);
    PutObservable(off_x_, i, &x_[i], 1);
    PutObservable(off_x0_, i, &x0_[i], 1);
  }

  const double noise_;
  int off_x_ = -1, off_x0_ = -1;
  std::vector<double> x_, x0_;  // (n) each
  std::vector<int> resets_;     // (n)
};

TEST(BatchEnvTest, ReportsItsShapeAndLayout) {
  PointEnv env(3, 1, 10, 0.0);
  EXPECT_EQ(env.num_envs(), 3);
  EXPECT_EQ(env.obs_dim(), 2);
  EXPECT_EQ(env.act_dim(), 1);
  EXPECT_DOUBLE_EQ(env.control_dt(), 0.05);
  EXPECT_EQ(env.max_episode_steps(), 10);
  EXPECT_EQ(env.layout().total_dim(), 2);
  EXPECT_EQ(env.policy_obs().size(), 6u);
  EXPECT_EQ(env.observables().size(), 3);
  EXPECT_EQ(env.terminated().size(), 3u);
  EXPECT_EQ(env.truncated().size(), 3u);
  EXPECT_EQ(env.episode_step().size(), 3u);
}

TEST(BatchEnvTest, AnEmptyBatchBecomesOneEnv) {
  PointEnv env(0, 1, 10, 0.0);
  EXPECT_EQ(env.num_envs(), 1);
  EXPECT_EQ(env.policy_obs().size(), 2u);
}

TEST(BatchEnvTest, ResetSeedsEnvIFromSeedAndIndex) {
  PointEnv env(5, 2, 10, 0.0);
  env.Reset(42);
  for (int i = 0; i < 5; ++i) {
    base::Rng expected = base::Rng::ForStream(42, static_cast<uint64_t>(i));
    EXPECT_EQ(env.x0(i), expected.Uniform(-1.0, 1.0)) << "env " << i;
    EXPECT_EQ(env.episode_step()[i], 0);
    EXPECT_EQ(env.terminated()[i], 0);
    EXPECT_EQ(env.truncated()[i], 0);
  }
  // the same seed again gives the same starts; another seed others
  env.Reset(42);
  EXPECT_EQ(env.x0(3), base::Rng::ForStream(42, 3).Uniform(-1.0, 1.0));
  env.Reset(43);
  EXPECT_NE(env.x0(3), base::Rng::ForStream(42, 3).Uniform(-1.0, 1.0));
}

TEST(BatchEnvTest, OutputsAreWrittenPerEnvComponentMajor) {
  PointEnv env(4, 1, 10, 0.0);
  env.Reset(7);
  const std::vector<double>& d = env.observables().data();
  ASSERT_EQ(d.size(), 8u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(d[0 * 4 + i], env.x(i));   // component 0: x
    EXPECT_EQ(d[1 * 4 + i], env.x0(i));  // component 1: x0
    EXPECT_EQ(env.policy_obs()[i * 2], static_cast<float>(env.x(i)));
  }
  // an observable the task did not declare is skipped, not written anywhere
  PointEnv bare(4, 1, 10, 0.0, /*declare_x0=*/false);
  EXPECT_EQ(bare.observables().data().size(), 4u);
}

TEST(BatchEnvTest, StepCountsAndTruncatesAtTheLimit) {
  PointEnv env(2, 1, 3, 0.0);
  env.Reset(1);
  const std::vector<float> still = {0.0f, 0.0f};
  for (int t = 1; t <= 3; ++t) {
    env.Step(still);
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(env.episode_step()[i], t);
      EXPECT_EQ(env.terminated()[i], 0);
      EXPECT_EQ(env.truncated()[i], t == 3 ? 1 : 0) << "step " << t;
    }
  }
  env.ResetDone();
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(env.episode_step()[i], 0);
    EXPECT_EQ(env.truncated()[i], 0);
    EXPECT_EQ(env.resets(i), 3);  // constructor, Reset(1), ResetDone
  }
}

TEST(BatchEnvTest, AFailureTerminatesAndIsNotAlsoATimeOut) {
  PointEnv env(2, 1, 2, 0.0);
  env.Reset(1);
  // env 0 jumps out of bounds on the last step of its episode; env 1 stays
  env.Step(std::vector<float>{0.0f, 0.0f});
  env.Step(std::vector<float>{5.0f, 0.0f});
  EXPECT_EQ(env.terminated()[0], 1);
  EXPECT_EQ(env.truncated()[0], 0);
  EXPECT_EQ(env.terminated()[1], 0);
  EXPECT_EQ(env.truncated()[1], 1);
}

TEST(BatchEnvTest, ResetDoneResetsOnlyFlaggedEnvsAndKeepsTheOthersStreams) {
  PointEnv env(3, 2, 100, 0.0);
  env.Reset(9);
  const double x1 = env.x(1);
  env.Step(std::vector<float>{0.0f, 5.0f, 0.0f});  // env 1 fails
  ASSERT_EQ(env.terminated()[1], 1);
  env.ResetDone();
  EXPECT_EQ(env.terminated()[1], 0);
  EXPECT_EQ(env.episode_step()[1], 0);
  EXPECT_EQ(env.resets(1), 3);
  // env 1's second start is its stream's second draw
  base::Rng stream = base::Rng::ForStream(9, 1);
  EXPECT_EQ(stream.Uniform(-1.0, 1.0), x1);
  EXPECT_EQ(env.x0(1), stream.Uniform(-1.0, 1.0));
  // the others were left alone
  for (int i : {0, 2}) {
    EXPECT_EQ(env.episode_step()[i], 1);
    EXPECT_EQ(env.resets(i), 2);
  }
}

// A noisy trajectory with resets, as training would run it.
std::vector<double> Trajectory(int num_envs, int threads) {
  PointEnv env(num_envs, threads, 7, 0.6);
  env.Reset(2024);
  std::vector<double> out;
  std::vector<float> actions(num_envs);
  for (int t = 0; t < 40; ++t) {
    for (int i = 0; i < num_envs; ++i) actions[i] = (i + t) % 3 == 0 ? 0.3f : -0.2f;
    env.Step(actions);
    for (int i = 0; i < num_envs; ++i) {
      out.push_back(env.x(i));
      out.push_back(env.terminated()[i] + 2.0 * env.truncated()[i]);
    }
    env.ResetDone();
  }
  return out;
}

TEST(BatchEnvTest, ResultsDoNotDependOnTheThreadCount) {
  const std::vector<double> one = Trajectory(37, 1);
  EXPECT_EQ(Trajectory(37, 2), one);
  EXPECT_EQ(Trajectory(37, 4), one);
  // and the run terminates and truncates some episodes, so resets were exercised
  int terminated = 0, truncated = 0;
  for (size_t k = 1; k < one.size(); k += 2) {
    terminated += one[k] == 1.0;
    truncated += one[k] == 2.0;
  }
  EXPECT_GT(terminated, 0);
  EXPECT_GT(truncated, 0);
}

TEST(BatchEnvTest, ScriptedLookupRunsAKnownControllerOnly) {
  PointEnv env(2, 1, 10, 0.0);
  std::vector<float> actions = {0.5f, 0.5f};
  EXPECT_FALSE(env.ScriptedActions("scripted:nothing", actions));
  EXPECT_EQ(actions[0], 0.5f);
  EXPECT_TRUE(env.ScriptedActions("scripted:still", actions));
  EXPECT_EQ(actions[0], 0.0f);
  EXPECT_EQ(actions[1], 0.0f);
}

}  // namespace
}  // namespace rewardc::sim
