// pendulum_reproduce: trains PPO on the pendulum swing-up and reports whether
// the average return reaches the RLtools target (>= -200 on Pendulum-v1
// within 300k steps), how many steps and how much wall time it took.
//
// Usage: pendulum_reproduce [--seeds N] [--eval-every N] [--json PATH] [key=value ...]
// where key is a PpoConfig field (see SetField) or `envs`, e.g. total_steps=300000.
// Each seed trains once. Every eval_every steps (default 10k) the
// deterministic policy is evaluated on 32 fixed start states; the table
// reports the first evaluation at or above -200 (steps, training seconds
// without the evaluations, its return), then the return after the full run.
// The exit status is 0 when at least one seed reached the target.
#include <fmt/format.h>

#include <chrono>
#include <cstdlib>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/bench_json.h"
#include "rl/policy.h"
#include "rl/ppo.h"
#include "sim/pendulum/pendulum.h"

namespace {

using rewardc::rl::PpoConfig;

constexpr double kTargetReturn = -200.0;
constexpr int kEvalEpisodes = 32;

// The tuned configuration: 8 envs x 128 steps per rollout, 4 epochs of 8
// minibatches of 128, a fixed learning rate (the KL-adaptive rule raised it
// too far here), γ = 0.95: a short horizon suits the pendulum.
PpoConfig TunedConfig() {
  PpoConfig c;
  c.total_steps = 300'000;
  c.rollout_steps = 128;
  c.gamma = 0.95;
  c.lambda = 0.95;
  c.learning_epochs = 4;
  c.mini_batches = 8;
  c.learning_rate = 1e-3;
  c.kl_adaptive_lr = false;
  c.reward_scale = 0.1;
  c.value_loss_scale = 1.0;
  c.network.hidden = {64, 64};
  c.grad_chunk_size = 256;
  return c;
}

double Evaluate(const rewardc::rl::Policy& policy) {
  rewardc::sim::PendulumEnv env(rewardc::sim::PendulumOptions{.num_envs = kEvalEpisodes});
  rewardc::sim::PendulumGymReward reward(env.layout());
  env.Reset(424242);
  std::vector<float> actions(kEvalEpisodes);
  std::vector<double> r(kEvalEpisodes);
  rewardc::rl::ActScratch scratch;
  double total = 0.0;
  for (int t = 0; t < env.max_episode_steps(); ++t) {
    Act(policy, env.policy_obs(), kEvalEpisodes, actions, scratch);
    env.Step(actions);
    reward.Evaluate(env.observables(), r, {});
    for (double v : r) total += v;
  }
  return total / kEvalEpisodes;
}

// Applies one key=value setting; false for an unknown key.
bool SetField(PpoConfig& c, int& envs, const std::string& key, double v) {
  const auto i = [v] { return static_cast<int>(v); };
  const std::map<std::string, std::function<void()>> setters = {
      {"envs", [&] { envs = i(); }},
      {"total_steps", [&] { c.total_steps = static_cast<int64_t>(v); }},
      {"rollout_steps", [&] { c.rollout_steps = i(); }},
      {"gamma", [&] { c.gamma = v; }},
      {"lambda", [&] { c.lambda = v; }},
      {"learning_epochs", [&] { c.learning_epochs = i(); }},
      {"mini_batches", [&] { c.mini_batches = i(); }},
      {"learning_rate", [&] { c.learning_rate = v; }},
      {"kl_adaptive_lr", [&] { c.kl_adaptive_lr = v != 0.0; }},
      {"kl_threshold", [&] { c.kl_threshold = v; }},
      {"reward_scale", [&] { c.reward_scale = v; }},
      {"value_loss_scale", [&] { c.value_loss_scale = v; }},
      {"entropy_loss_scale", [&] { c.entropy_loss_scale = v; }},
      {"initial_log_std", [&] { c.network.initial_log_std = static_cast<float>(v); }},
      {"hidden",
       [&] {
         c.network.hidden = {i(), i()};
       }},
      {"shared", [&] { c.network.shared = v != 0.0; }},
      {"clip_values", [&] { c.clip_values = v != 0.0; }},
      {"normalize_values", [&] { c.normalize_values = v != 0.0; }},
      {"grad_norm_clip", [&] { c.grad_norm_clip = v; }},
      {"ratio_clip", [&] { c.ratio_clip = v; }},
      {"num_threads", [&] { c.num_threads = i(); }},
      {"grad_chunk_size", [&] { c.grad_chunk_size = i(); }},
  };
  const auto it = setters.find(key);
  if (it == setters.end()) return false;
  it->second();
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  PpoConfig config = TunedConfig();
  int envs = 8;
  int seeds = 5;
  int64_t eval_every = 10'000;
  std::string json_path;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--seeds" && i + 1 < argc) {
      seeds = std::atoi(argv[++i]);
    } else if (arg == "--eval-every" && i + 1 < argc) {
      eval_every = std::atoll(argv[++i]);
    } else if (arg == "--json" && i + 1 < argc) {
      json_path = argv[++i];
    } else if (const auto eq = arg.find('='); eq != std::string::npos) {
      if (!SetField(config, envs, arg.substr(0, eq), std::atof(arg.c_str() + eq + 1))) {
        fmt::print(stderr, "unknown setting `{}`\n", arg.substr(0, eq));
        return 2;
      }
    } else {
      fmt::print(stderr,
                 "usage: pendulum_reproduce [--seeds N] [--eval-every N] [--json PATH] "
                 "[key=value ...]\n");
      return 2;
    }
  }
  if (const rewardc::base::Status status = rewardc::rl::ValidatePpoConfig(config, envs); !status) {
    fmt::print(stderr, "error: {}\n", status.message());
    return 2;
  }

  fmt::print("pendulum swing-up, PPO, target mean return >= {} within {} steps\n", kTargetReturn,
             config.total_steps);
  fmt::print("envs {}, rollout {}, epochs {}, minibatches {}, lr {}, gamma {}, hidden {}x{}\n\n",
             envs, config.rollout_steps, config.learning_epochs, config.mini_batches,
             config.learning_rate, config.gamma, config.network.hidden.at(0),
             config.network.hidden.size());
  // steps / seconds: to the first evaluation at or above the target (or the whole run)
  fmt::print("{:>5} {:>10} {:>12} {:>10} {:>10} {:>10} {:>12}\n", "seed", "reached", "steps",
             "seconds", "return", "final", "steps/s");
  nlohmann::json runs = nlohmann::json::array();
  int reached_count = 0;
  double reached_seconds = 0.0;
  for (int seed = 0; seed < seeds; ++seed) {
    rewardc::sim::PendulumEnv env(rewardc::sim::PendulumOptions{.num_envs = envs});
    rewardc::sim::PendulumGymReward reward(env.layout());
    rewardc::base::Rng rng(1000 + seed);
    bool reached = false;
    int64_t reached_step = 0;
    double reached_time = 0.0;
    double last_return = 0.0;
    double eval_seconds = 0.0;  // evaluation time, excluded from the training time
    int64_t next_eval = eval_every;
    const rewardc::base::Expected<rewardc::rl::TrainResult> result =
        rewardc::rl::Train(env, reward, config, rng, [&](const rewardc::rl::TrainProgress& p) {
          if (reached || p.step < next_eval) return;
          next_eval += eval_every;
          const auto t0 = std::chrono::steady_clock::now();
          last_return = Evaluate(*p.policy);
          eval_seconds +=
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          if (last_return >= kTargetReturn) {
            reached = true;
            reached_step = p.step;
            reached_time = p.elapsed_seconds - eval_seconds;
          }
        });
    if (!reached) {
      last_return = Evaluate(result->policy);
      reached = last_return >= kTargetReturn;
      reached_step = result->summary.total_steps;
      reached_time = result->summary.wall_time_seconds - eval_seconds;
    }
    const double final_return = Evaluate(result->policy);
    if (reached) {
      ++reached_count;
      reached_seconds += reached_time;
    }
    fmt::print("{:>5} {:>10} {:>12} {:>10.2f} {:>10.1f} {:>10.1f} {:>12.0f}\n", seed,
               reached ? "yes" : "no", reached_step, reached_time, last_return, final_return,
               result->summary.steps_per_second);
    runs.push_back({{"seed", seed},
                    {"reached", reached},
                    {"steps", reached_step},
                    {"seconds", reached_time},
                    {"return_at_reach", last_return},
                    {"final_return", final_return},
                    {"total_seconds", result->summary.wall_time_seconds - eval_seconds},
                    {"train_episode_reward", result->summary.mean_episode_reward}});
  }
  fmt::print("\nreached {} of {} seeds", reached_count, seeds);
  if (reached_count > 0) fmt::print(", mean time {:.2f} s", reached_seconds / reached_count);
  fmt::print("\n");
  if (!json_path.empty()) {
    if (!rewardc::bench::WriteJson("pendulum_reproduce", json_path, nlohmann::json{{"runs", runs}}))
      return 1;
  }
  return reached_count > 0 ? 0 : 1;
}
