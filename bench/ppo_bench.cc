// ppo_bench: PPO training throughput on the pendulum, and where the time goes.
//
// Prints a table of samples per second (rollout + update) for a few batch
// shapes and thread counts, with the share of env stepping, reward
// evaluation, rollout inference and the update, and writes the same as JSON
// (default ppo_bench.json; `--json PATH` to change, `--steps N` per row).
#include <fmt/format.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "compiler/compile.h"
#include "rl/ppo.h"
#include "rl/ppo_settings.h"
#include "sim/pendulum/pendulum.h"
#include "sim/quadcopter/quadcopter_env.h"

namespace {

struct Row {
  const char* name;
  int envs;
  int rollout_steps;
  int epochs;
  int mini_batches;
  int hidden;
  int threads;
};

}  // namespace

int main(int argc, char** argv) {
  std::string json_path = "ppo_bench.json";
  int64_t steps = 200'000;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string arg = argv[i];
    if (arg == "--json") {
      json_path = argv[i + 1];
    } else if (arg == "--steps") {
      steps = std::atoll(argv[i + 1]);
    } else {
      fmt::print(stderr, "usage: ppo_bench [--json PATH] [--steps N]\n");
      return 2;
    }
  }
  const std::vector<Row> rows = {
      {"pendulum tuned", 8, 128, 4, 8, 64, 1},
      {"pendulum 64 envs", 64, 32, 4, 8, 64, 1},
      {"pendulum 64 envs, 2 thr", 64, 32, 4, 8, 64, 2},
      {"wide 256-256, 64 envs", 64, 32, 4, 4, 256, 1},
      {"wide 256-256, 2 thr", 64, 32, 4, 4, 256, 2},
  };
  fmt::print("{:<26} {:>6} {:>4} {:>7} {:>12} {:>7} {:>7} {:>7} {:>7}\n", "config", "envs", "thr",
             "params", "samples/s", "env%", "rew%", "fwd%", "upd%");
  nlohmann::json out = nlohmann::json::array();
  // one table row and one JSON entry per configuration
  const auto Report = [&](const std::string& name, int envs, int threads, const rewardc::rl::TrainResult& result,
                          nlohmann::json extra) {
    const rewardc::rl::TrainSummary& s = result.summary;
    const rewardc::rl::TrainTimings& t = s.timings;
    const double total = s.wall_time_seconds;
    const auto pct = [&](double x) { return 100.0 * x / total; };
    fmt::print("{:<26} {:>6} {:>4} {:>7} {:>12.0f} {:>7.1f} {:>7.1f} {:>7.1f} {:>7.1f}\n", name, envs, threads,
               result.policy.model.num_params(), s.steps_per_second, pct(t.env_step), pct(t.reward),
               pct(t.forward), pct(t.update));
    nlohmann::json row = {{"config", name},
                          {"envs", envs},
                          {"threads", threads},
                          {"params", result.policy.model.num_params()},
                          {"steps", s.total_steps},
                          {"samples_per_second", s.steps_per_second},
                          {"seconds",
                           {{"total", total},
                            {"env_step", t.env_step},
                            {"reward", t.reward},
                            {"forward", t.forward},
                            {"update", t.update}}}};
    for (const auto& [k, v] : extra.items()) row[k] = v;
    out.push_back(row);
  };
  for (const Row& r : rows) {
    rewardc::sim::PendulumEnv env(rewardc::sim::PendulumOptions{.num_envs = r.envs});
    rewardc::sim::PendulumGymReward reward(env.layout());
    rewardc::rl::PpoConfig c;
    c.total_steps = steps;
    c.rollout_steps = r.rollout_steps;
    c.learning_epochs = r.epochs;
    c.mini_batches = r.mini_batches;
    c.network.hidden = {r.hidden, r.hidden};
    c.num_threads = r.threads;
    rewardc::base::Rng rng(1);
    const rewardc::rl::TrainResult result = rewardc::rl::Train(env, reward, c, rng);
    if (!result.ok()) {
      fmt::print(stderr, "{}: {}\n", r.name, result.error);
      return 1;
    }
    Report(r.name, r.envs, r.threads, result, {{"rollout_steps", r.rollout_steps},
                                               {"learning_epochs", r.epochs},
                                               {"mini_batches", r.mini_batches},
                                               {"hidden", {r.hidden, r.hidden}}});
  }
  // the quadcopter with its task's [ppo] settings (64-64) and the compiled manual reward
  rewardc::tasks::LoadResult task = rewardc::tasks::LoadTask("quadcopter/hovering");
  if (!task.spec) {
    fmt::print(stderr, "cannot load quadcopter/hovering\n");
    return 1;
  }
  const std::string manual = [&] {
    std::ifstream in(task.spec->manual_reward);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }();
  for (int threads : {1, 2}) {
    rewardc::rl::PpoConfigResult settings = rewardc::rl::ReadPpoConfig(*task.spec);
    if (!settings.ok()) {
      fmt::print(stderr, "{}\n", settings.error);
      return 1;
    }
    rewardc::rl::PpoConfig c = settings.settings.config;
    c.total_steps = steps;
    c.num_threads = threads;
    std::vector<std::string> errors;
    auto env = rewardc::sim::MakeQuadcopterEnv(*task.spec, {settings.settings.num_envs, threads}, &errors);
    rewardc::compiler::Compiled reward = rewardc::compiler::Compile("hovering_manual.py", manual, *task.spec);
    if (!env || !reward.program) {
      fmt::print(stderr, "cannot build the hovering env or reward\n");
      return 1;
    }
    rewardc::base::Rng rng(1);
    const rewardc::rl::TrainResult result = rewardc::rl::Train(*env, *reward.program, c, rng);
    if (!result.ok()) {
      fmt::print(stderr, "quadcopter: {}\n", result.error);
      return 1;
    }
    Report(fmt::format("quadcopter hovering, {} thr", threads), settings.settings.num_envs, threads, result, {});
  }
  std::ofstream(json_path) << out.dump(2) << "\n";
  fmt::print("\nwrote {}\n", json_path);
  return 0;
}
