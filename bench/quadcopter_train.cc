// quadcopter_train: trains PPO on a quadcopter task with its manual reward
// (hand-written in C++, bench/handwritten_rewards.h) and the task file's
// [ppo] settings, then flies 100 trials with the deterministic policy and
// reports the share that meets the task's success goals.
//
// Usage: quadcopter_train --task quadcopter/hovering [--steps N] [--seed S]
//            [--threads K] [--trials N] [--eval-every N] [--json PATH]
//            [--save PATH] [--config key=value ...]
// --steps overrides total_steps, --threads sets both the env and the gradient
// threads, --config overrides one [ppo] key (rl/ppo_settings.h lists them).
// --eval-every N also evaluates every N training steps and reports the first
// evaluation at or above 95 %, with its training time (evaluations excluded).
//
// The success check is written here in C++ rather than run through the STL
// monitor, as a plain reading of the shipped goals (printed with the table):
//   reach-target tasks: eventually |pos - target| <= 0.2, and always
//                       0.5 <= z <= 5.0;
//   velocity tracking:  always from 1 s |v - v*| <= 0.2, always |z - 1| <= 0.2,
//                       and always 0.5 <= z <= 5.0.
// Each trial runs until its episode ends (time-out, or leaving the safe box /
// flipping); the goals are judged on the states it went through, the reset
// state included. Trials that ended early are also counted as "crashed".
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/bench_json.h"
#include "bench/handwritten_rewards.h"
#include "rl/policy.h"
#include "rl/policy_file.h"
#include "rl/ppo.h"
#include "rl/ppo_settings.h"
#include "sim/quadcopter/quadcopter_env.h"
#include "tasks/task_spec.h"

namespace {

using rewardc::sim::QuadcopterEnv;
using rewardc::sim::QuadcopterGoal;

constexpr double kSuccessTarget = 0.95;  // the paper's "good" verdict
constexpr uint64_t kEvalSeed = 777'000;  // trials use env seeds apart from training's

// Thresholds of the shipped [[success.goals]] (tasks/quadcopter/*.toml).
constexpr double kReachRadius = 0.2;        // m, |pos - target| for reaching the target
constexpr double kSafeZMin = 0.5;           // m, lowest allowed height
constexpr double kSafeZMax = 5.0;           // m, highest allowed height
constexpr double kVelocityTolerance = 0.2;  // m/s, |v - v*| after the acceleration phase
constexpr double kAccelerationTime = 1.0;   // s, the velocity goal starts here
constexpr double kCruiseHeight = 1.0;       // m, the height to hold
constexpr double kHeightTolerance = 0.2;    // m, |z - 1|

struct EvalResult {
  int trials = 0;
  int successes = 0;
  std::vector<std::string> goal_names;  // the task's goals, in file order
  std::vector<int> goal_successes;      // trials meeting each goal
  int crashed = 0;                      // episodes that ended before the time-out
  double mean_final_error = 0.0;        // distance (m) or velocity error (m/s) at the end
  // Last time (s) the distance or velocity error exceeded its tolerance,
  // averaged over the trials where it did: when the copter settles.
  double mean_settle_time = 0.0;
  nlohmann::json per_trial = nlohmann::json::array();  // success, settle time, first violation
  double seconds = 0.0;
  double rate() const { return trials > 0 ? static_cast<double>(successes) / trials : 0.0; }
};

// Flies `trials` episodes at once with the deterministic policy.
EvalResult Evaluate(const rewardc::rl::Policy& policy, const rewardc::tasks::TaskSpec& spec,
                    int trials, int threads) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::string> errors;
  std::unique_ptr<QuadcopterEnv> env =
      rewardc::sim::MakeQuadcopterEnv(spec, {.num_envs = trials, .num_threads = threads}, &errors);
  EvalResult r;
  r.trials = trials;
  for (const rewardc::tasks::Goal& g : spec.goals) r.goal_names.push_back(g.name);
  const bool velocity = env->config().goal == QuadcopterGoal::kTrackVelocity;
  const int num_goals = velocity ? 3 : 2;
  // per trial and goal: still holding (always) or already met (eventually)
  std::vector<uint8_t> goal(static_cast<size_t>(trials) * num_goals, 1);
  if (!velocity) {
    for (int e = 0; e < trials; ++e) goal[e * num_goals + 0] = 0;  // eventually: not yet
  }
  std::vector<uint8_t> running(trials, 1);
  std::vector<double> final_error(trials, 0.0);
  std::vector<double> settle_time(trials, 0.0);
  std::vector<double> first_violation(trials, -1.0);  // first time a goal stopped holding (s)
  const double dt = env->control_dt();

  // judges the current state of every running trial at time t
  const auto observe = [&](double t) {
    const auto pos = env->pos();
    const auto target = env->target_pos();
    const auto vel = env->linvel();
    const auto target_vel = env->target_vel();
    for (int e = 0; e < trials; ++e) {
      if (!running[e]) continue;
      uint8_t* g = &goal[e * num_goals];
      const double z = pos[e * 3 + 2];
      const bool safe = z >= kSafeZMin && z <= kSafeZMax;
      const uint8_t held[3] = {g[0], g[1], num_goals > 2 ? g[2] : uint8_t{1}};
      if (velocity) {
        double sq = 0.0;
        for (int k = 0; k < 3; ++k) {
          const double d = vel[e * 3 + k] - target_vel[e * 3 + k];
          sq += d * d;
        }
        final_error[e] = std::sqrt(sq);
        if (!(final_error[e] <= kVelocityTolerance)) settle_time[e] = t;
        // a small tolerance on the start time, so t = 1 s counts despite rounding
        if (t >= kAccelerationTime - 1e-9 && !(final_error[e] <= kVelocityTolerance)) g[0] = 0;
        if (!(std::abs(z - kCruiseHeight) <= kHeightTolerance)) g[1] = 0;
        if (!safe) g[2] = 0;
      } else {
        double sq = 0.0;
        for (int k = 0; k < 3; ++k) {
          const double d = pos[e * 3 + k] - target[e * 3 + k];
          sq += d * d;
        }
        final_error[e] = std::sqrt(sq);
        if (final_error[e] <= kReachRadius) {
          g[0] = 1;
        } else {
          settle_time[e] = t;
        }
        if (!safe) g[1] = 0;
      }
      const bool lost = (velocity && held[0] && !g[0]) || (held[1] && !g[1]) ||
                        (num_goals > 2 && held[2] && !g[2]);
      if (lost && first_violation[e] < 0.0) first_violation[e] = t;
    }
  };

  env->Reset(kEvalSeed);
  observe(0.0);
  std::vector<float> actions(static_cast<size_t>(trials) * rewardc::sim::kQuadcopterActDim);
  rewardc::rl::ActScratch scratch;
  for (int step = 1; step <= env->max_episode_steps(); ++step) {
    Act(policy, env->policy_obs(), trials, actions, scratch);
    env->Step(actions);
    observe(step * dt);
    bool any = false;
    for (int e = 0; e < trials; ++e) {
      if (!running[e]) continue;
      if (env->terminated()[e]) r.crashed += 1;
      if (env->terminated()[e] || env->truncated()[e]) running[e] = 0;
      any |= running[e] != 0;
    }
    if (!any) break;
    // ended trials are not reset: each env flies one episode
  }

  r.goal_successes.assign(num_goals, 0);
  int unsettled = 0;
  for (int e = 0; e < trials; ++e) {
    bool all = true;
    for (int k = 0; k < num_goals; ++k) {
      r.goal_successes[k] += goal[e * num_goals + k];
      all &= goal[e * num_goals + k] != 0;
    }
    r.successes += all ? 1 : 0;
    r.per_trial.push_back(
        {{"success", all},
         {"settle_time", settle_time[e]},
         {"first_violation", first_violation[e]},
         {"final_error", final_error[e]},
         {"target_pos", {env->target_pos()[e * 3], env->target_pos()[e * 3 + 1]}},
         {"target_vel", {env->target_vel()[e * 3], env->target_vel()[e * 3 + 1]}}});
    r.mean_final_error += final_error[e] / trials;
    if (settle_time[e] > 0.0) {
      r.mean_settle_time += settle_time[e];
      unsettled += 1;
    }
  }
  if (unsettled > 0) r.mean_settle_time /= unsettled;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

nlohmann::json ToJson(const rewardc::tasks::Value& value) {
  return std::visit([](const auto& v) { return nlohmann::json(v); }, value);
}

void Usage() {
  fmt::print(stderr,
             "usage: quadcopter_train --task ID [--steps N] [--seed S] [--threads K] "
             "[--trials N] [--eval-every N] [--json PATH] [--save PATH] "
             "[--config key=value ...]\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::string task_id = "quadcopter/hovering";
  int64_t steps = -1;  // -1: the task file's total_steps
  uint64_t seed = 1;
  int threads = 2;
  int trials = 100;
  int64_t eval_every = 0;
  std::string json_path = "quadcopter_train.json";
  std::string save_path;
  std::vector<std::string> overrides;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--task" && has_value) {
      task_id = argv[++i];
    } else if (arg == "--steps" && has_value) {
      steps = std::atoll(argv[++i]);
    } else if (arg == "--seed" && has_value) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (arg == "--threads" && has_value) {
      threads = std::atoi(argv[++i]);
    } else if (arg == "--trials" && has_value) {
      trials = std::atoi(argv[++i]);
    } else if (arg == "--eval-every" && has_value) {
      eval_every = std::atoll(argv[++i]);
    } else if (arg == "--json" && has_value) {
      json_path = argv[++i];
    } else if (arg == "--save" && has_value) {
      save_path = argv[++i];
    } else if (arg == "--config" && has_value) {
      overrides.push_back(argv[++i]);
    } else {
      Usage();
      return 2;
    }
  }
  if (threads < 1 || trials < 1) {
    Usage();
    return 2;
  }

  // task, settings, env, reward
  rewardc::tasks::LoadResult loaded = rewardc::tasks::LoadTask(task_id);
  if (!loaded.spec) {
    for (const auto& e : loaded.errors) fmt::print(stderr, "{}\n", rewardc::tasks::ToString(e));
    return 2;
  }
  const rewardc::tasks::TaskSpec& spec = *loaded.spec;
  if (spec.robot != "quadcopter") {
    fmt::print(stderr, "error: `{}` is not a quadcopter task\n", spec.id);
    return 2;
  }
  rewardc::rl::TaskPpoSettings settings;
  if (const rewardc::base::Status status = rewardc::rl::ApplyPpoValues(spec.ppo, &settings);
      !status) {
    fmt::print(stderr, "error: {}: [ppo]: {}\n", spec.path.string(), status.message());
    return 2;
  }
  for (const std::string& o : overrides) {
    const size_t eq = o.find('=');
    if (eq == std::string::npos) {
      fmt::print(stderr, "error: --config takes key=value, not `{}`\n", o);
      return 2;
    }
    const rewardc::base::Status status = rewardc::rl::SetPpoField(
        o.substr(0, eq), rewardc::rl::ParsePpoValueText(o.substr(eq + 1)), &settings);
    if (!status) {
      fmt::print(stderr, "error: --config: {}\n", status.message());
      return 2;
    }
  }
  rewardc::rl::PpoConfig& config = settings.config;
  if (steps > 0) config.total_steps = steps;
  config.num_threads = threads;
  if (const rewardc::base::Status status =
          rewardc::rl::ValidatePpoConfig(config, settings.num_envs);
      !status) {
    fmt::print(stderr, "error: {}\n", status.message());
    return 2;
  }
  std::vector<std::string> errors;
  std::unique_ptr<QuadcopterEnv> env = rewardc::sim::MakeQuadcopterEnv(
      spec, {.num_envs = settings.num_envs, .num_threads = threads}, &errors);
  if (env == nullptr) {
    for (const auto& e : errors) fmt::print(stderr, "error: {}\n", e);
    return 2;
  }
  auto made_reward = rewardc::bench::MakeHandwrittenReward(spec.id, env->layout());
  if (!made_reward) {
    fmt::print(stderr, "error: {}\n", made_reward.error());
    return 2;
  }
  std::unique_ptr<rewardc::runtime::RewardFunction> reward = std::move(made_reward).value();

  fmt::print("{}: PPO on the hand-written manual reward, {} envs, {} steps, seed {}, {} threads\n",
             spec.id, settings.num_envs, config.total_steps, seed, threads);
  fmt::print("network {} {}, rollout {}, epochs {}, minibatches {}, lr {}{}, gamma {}\n",
             fmt::join(config.network.hidden, "-"),
             rewardc::rl::ActivationName(config.network.activation), config.rollout_steps,
             config.learning_epochs, config.mini_batches, config.learning_rate,
             config.kl_adaptive_lr ? fmt::format(" (KL-adaptive, {})", config.kl_threshold) : "",
             config.gamma);
  for (const rewardc::tasks::Goal& g : spec.goals) fmt::print("  {}: {}\n", g.name, g.formula);

  // train, evaluating on the way if asked
  rewardc::base::Rng rng(seed);
  double eval_seconds = 0.0;  // spent in evaluations during training
  int64_t next_eval = eval_every;
  int64_t reached_step = -1;
  double reached_seconds = 0.0;
  nlohmann::json evals = nlohmann::json::array();
  const rewardc::base::Expected<rewardc::rl::TrainResult> result =
      rewardc::rl::Train(*env, *reward, config, rng, [&](const rewardc::rl::TrainProgress& p) {
        if (eval_every <= 0 || p.step < next_eval) return;
        next_eval += eval_every;
        const EvalResult e = Evaluate(*p.policy, spec, trials, threads);
        eval_seconds += e.seconds;
        const double train_seconds = p.elapsed_seconds - eval_seconds;
        fmt::print(
            "  step {:>9}  {:>6.1f} s  success {:>5.1f} %  crashed {:>3}  settle {:>5.2f} s  "
            "reward {:>8.1f}  lr {:.2e}\n",
            p.step, train_seconds, 100.0 * e.rate(), e.crashed, e.mean_settle_time,
            p.episode_reward, p.learning_rate);
        evals.push_back({{"step", p.step},
                         {"seconds", train_seconds},
                         {"success_rate", e.rate()},
                         {"episode_reward", p.episode_reward}});
        if (reached_step < 0 && e.rate() >= kSuccessTarget) {
          reached_step = p.step;
          reached_seconds = train_seconds;
        }
      });
  if (!result.ok()) {
    fmt::print(stderr, "error: {}\n", result.error());
    return 1;
  }
  const rewardc::rl::TrainSummary& s = result->summary;
  const double train_seconds = s.wall_time_seconds - eval_seconds;
  const EvalResult eval = Evaluate(result->policy, spec, trials, threads);

  fmt::print("\n{}\n", s.BriefReport());
  fmt::print("\n{:<30} {:>9} {:>8} {:>11} {:>9} {:>10}\n", "task", "success", "crashed", "steps",
             "seconds", "steps/s");
  fmt::print("{:<30} {:>8.1f}% {:>8} {:>11} {:>9.1f} {:>10.0f}\n", spec.id, 100.0 * eval.rate(),
             eval.crashed, s.total_steps, train_seconds, s.total_steps / train_seconds);
  for (size_t k = 0; k < eval.goal_successes.size(); ++k) {
    fmt::print("  {:<12} {:>5.1f} %\n", k < eval.goal_names.size() ? eval.goal_names[k] : "goal",
               100.0 * eval.goal_successes[k] / eval.trials);
  }
  fmt::print("  mean final {} {:.3f}\n",
             env->config().goal == QuadcopterGoal::kTrackVelocity ? "velocity error (m/s)"
                                                                  : "distance (m)",
             eval.mean_final_error);
  fmt::print("  mean settle time {:.2f} s (last time outside the tolerance)\n",
             eval.mean_settle_time);
  if (eval_every > 0) {
    if (reached_step >= 0) {
      fmt::print("  first evaluation >= 95 %: step {}, {:.1f} s\n", reached_step, reached_seconds);
    } else {
      fmt::print("  no evaluation reached 95 %\n");
    }
  }

  if (!save_path.empty()) {
    if (const rewardc::base::Status status = rewardc::rl::SavePolicy(result->policy, save_path);
        !status) {
      fmt::print(stderr, "error: {}\n", status.message());
    }
  }
  nlohmann::json ppo = nlohmann::json::object();
  for (const auto& [key, value] : rewardc::rl::PpoValues(settings)) ppo[key] = ToJson(value);
  nlohmann::json goals = nlohmann::json::array();
  for (size_t k = 0; k < eval.goal_successes.size(); ++k) {
    goals.push_back({{"name", k < eval.goal_names.size() ? eval.goal_names[k] : "goal"},
                     {"success_rate", static_cast<double>(eval.goal_successes[k]) / eval.trials}});
  }
  const nlohmann::json out = {
      {"task", spec.id},
      {"seed", seed},
      {"threads", threads},
      {"ppo", ppo},
      {"trials", eval.trials},
      {"success_rate", eval.rate()},
      {"goals", goals},
      {"crashed", eval.crashed},
      {"mean_final_error", eval.mean_final_error},
      {"mean_settle_time", eval.mean_settle_time},
      {"steps", s.total_steps},
      {"seconds", train_seconds},
      {"steps_per_second", s.total_steps / train_seconds},
      {"first_step_at_target", reached_step},
      {"first_seconds_at_target", reached_step >= 0 ? nlohmann::json(reached_seconds) : nullptr},
      {"evaluations", evals},
      {"per_trial", eval.per_trial},
      {"summary", s.ToJson()},
  };
  if (!rewardc::bench::WriteJson("quadcopter_train", json_path, out)) return 1;
  fmt::print("wrote {}\n", json_path);
  return eval.rate() >= kSuccessTarget ? 0 : 1;
}
