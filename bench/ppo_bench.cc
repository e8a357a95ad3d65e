// ppo_bench: PPO training throughput, and where the time goes.
//
// Trains the pendulum (a few batch shapes) and the quadcopter hovering task
// (its [ppo] settings, the compiled manual reward) for a fixed number of
// steps with 1 and 2 threads, and prints per row: samples per second of wall
// time, samples per CPU-second (all threads of the process: what a quiet
// core would give, and less disturbed by other processes on a shared
// machine), and the shares of env stepping, reward evaluation, rollout
// inference and the update in the wall time. The same goes to JSON
// (default ppo_bench.json), with the load average before and after.
//
//   ppo_bench [--json PATH] [--steps N] [--only pendulum|quadcopter] [--threads K]
//             [--config key=value ...]     (quadcopter rows: override [ppo] keys)
//
// Instruction counts, which do not depend on the load at all:
//   valgrind --tool=callgrind build/bench/ppo_bench --only quadcopter --steps 32768 --threads 1
#include <fmt/format.h>
#include <sys/resource.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "bench/bench_json.h"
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

// User + system time of every thread of this process so far, in seconds.
double ProcessCpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const auto seconds = [](const timeval& t) { return t.tv_sec + 1e-6 * t.tv_usec; };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

// The 1-minute load average, or -1 when it cannot be read.
double LoadAverage() {
  std::ifstream in("/proc/loadavg");
  double load = -1.0;
  in >> load;
  return load;
}

void Usage() {
  fmt::print(stderr,
             "usage: ppo_bench [--json PATH] [--steps N] [--only pendulum|quadcopter] "
             "[--threads K] [--config key=value ...]\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::string json_path = "ppo_bench.json";
  int64_t steps = 200'000;
  std::string only;
  int only_threads = 0;  // 0: 1 and 2
  std::vector<std::string> overrides;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string arg = argv[i];
    if (arg == "--json") {
      json_path = argv[i + 1];
    } else if (arg == "--steps") {
      steps = std::atoll(argv[i + 1]);
    } else if (arg == "--only") {
      only = argv[i + 1];
    } else if (arg == "--threads") {
      only_threads = std::atoi(argv[i + 1]);
    } else if (arg == "--config") {
      overrides.push_back(argv[i + 1]);
    } else {
      Usage();
      return 2;
    }
  }
  if (argc % 2 == 0 || steps < 1 || only_threads < 0 ||
      (!only.empty() && only != "pendulum" && only != "quadcopter")) {
    Usage();
    return 2;
  }
  const std::vector<int> thread_counts =
      only_threads > 0 ? std::vector<int>{only_threads} : std::vector<int>{1, 2};
  const double load_before = LoadAverage();
  fmt::print("{:<28} {:>5} {:>4} {:>7} {:>10} {:>11} {:>6} {:>6} {:>6} {:>6}\n", "config", "envs",
             "thr", "params", "samples/s", "per cpu-s", "env%", "rew%", "fwd%", "upd%");
  nlohmann::json rows_json = nlohmann::json::array();
  // one table row and one JSON entry per configuration
  const auto report = [&](const std::string& name, int envs, int threads, double cpu_seconds,
                          const rewardc::rl::TrainResult& result, nlohmann::json extra) {
    const rewardc::rl::TrainSummary& s = result.summary;
    const rewardc::rl::TrainTimings& t = s.timings;
    const double total = s.wall_time_seconds;
    const auto pct = [&](double x) { return 100.0 * x / total; };
    const double per_cpu = cpu_seconds > 0.0 ? s.total_steps / cpu_seconds : 0.0;
    fmt::print("{:<28} {:>5} {:>4} {:>7} {:>10.0f} {:>11.0f} {:>6.1f} {:>6.1f} {:>6.1f} {:>6.1f}\n",
               name, envs, threads, result.policy.model.num_params(), s.steps_per_second, per_cpu,
               pct(t.env_step), pct(t.reward), pct(t.forward), pct(t.update));
    nlohmann::json row = {{"config", name},
                          {"envs", envs},
                          {"threads", threads},
                          {"params", result.policy.model.num_params()},
                          {"steps", s.total_steps},
                          {"samples_per_second", s.steps_per_second},
                          {"samples_per_cpu_second", per_cpu},
                          {"cpu_seconds", cpu_seconds},
                          {"seconds",
                           {{"total", total},
                            {"env_step", t.env_step},
                            {"reward", t.reward},
                            {"forward", t.forward},
                            {"update", t.update}}}};
    for (const auto& [k, v] : extra.items()) row[k] = v;
    rows_json.push_back(row);
  };

  if (only.empty() || only == "pendulum") {
    const std::vector<Row> rows = {
        {"pendulum tuned", 8, 128, 4, 8, 64, 1},
        {"pendulum 64 envs", 64, 32, 4, 8, 64, 1},
        {"pendulum 64 envs, 2 thr", 64, 32, 4, 8, 64, 2},
        {"wide 256-256, 64 envs", 64, 32, 4, 4, 256, 1},
        {"wide 256-256, 2 thr", 64, 32, 4, 4, 256, 2},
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
      const double cpu_start = ProcessCpuSeconds();
      const rewardc::base::Expected<rewardc::rl::TrainResult> result =
          rewardc::rl::Train(env, reward, c, rng);
      const double cpu = ProcessCpuSeconds() - cpu_start;
      if (!result.ok()) {
        fmt::print(stderr, "{}: {}\n", r.name, result.error());
        return 1;
      }
      report(r.name, r.envs, r.threads, cpu, *result,
             {{"rollout_steps", r.rollout_steps},
              {"learning_epochs", r.epochs},
              {"mini_batches", r.mini_batches},
              {"hidden", {r.hidden, r.hidden}}});
    }
  }

  if (only.empty() || only == "quadcopter") {
    // the quadcopter with its task's [ppo] settings and the compiled manual reward
    rewardc::tasks::LoadResult task = rewardc::tasks::LoadTask("quadcopter/hovering");
    if (!task.spec) {
      fmt::print(stderr, "cannot load quadcopter/hovering\n");
      return 1;
    }
    const std::string manual = [&] {
      std::ifstream in(task.spec->manual_reward);
      return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }();
    rewardc::base::Expected<rewardc::rl::TaskPpoSettings> settings =
        rewardc::rl::ReadPpoConfig(*task.spec);
    if (!settings) {
      fmt::print(stderr, "{}\n", settings.error());
      return 1;
    }
    for (const std::string& o : overrides) {
      const size_t eq = o.find('=');
      const std::string error =
          eq == std::string::npos
              ? fmt::format("--config takes key=value, not `{}`", o)
              : rewardc::rl::SetPpoField(
                    o.substr(0, eq), rewardc::rl::ParsePpoValueText(o.substr(eq + 1)), &*settings)
                    .message();
      if (!error.empty()) {
        fmt::print(stderr, "error: {}\n", error);
        return 2;
      }
    }
    for (int threads : thread_counts) {
      rewardc::rl::PpoConfig c = settings->config;
      c.total_steps = steps;
      c.num_threads = threads;
      if (const rewardc::base::Status status =
              rewardc::rl::ValidatePpoConfig(c, settings->num_envs);
          !status) {
        fmt::print(stderr, "error: {}\n", status.message());
        return 2;
      }
      std::vector<std::string> errors;
      auto env =
          rewardc::sim::MakeQuadcopterEnv(*task.spec, {settings->num_envs, threads}, &errors);
      rewardc::compiler::Compiled reward =
          rewardc::compiler::Compile("hovering_manual.py", manual, *task.spec);
      if (!env || !reward.program) {
        fmt::print(stderr, "cannot build the hovering env or reward\n");
        return 1;
      }
      rewardc::base::Rng rng(1);
      const double cpu_start = ProcessCpuSeconds();
      const rewardc::base::Expected<rewardc::rl::TrainResult> result =
          rewardc::rl::Train(*env, *reward.program, c, rng);
      const double cpu = ProcessCpuSeconds() - cpu_start;
      if (!result.ok()) {
        fmt::print(stderr, "quadcopter: {}\n", result.error());
        return 1;
      }
      nlohmann::json ppo = nlohmann::json::object();
      for (const auto& [k, v] : rewardc::rl::PpoValues(*settings)) {
        std::visit([&](const auto& x) { ppo[k] = x; }, v);
      }
      report(fmt::format("quadcopter hovering, {} thr", threads), settings->num_envs, threads, cpu,
             *result, {{"ppo", ppo}});
    }
  }
  const double load_after = LoadAverage();
  fmt::print("\nload average (1 min): {:.2f} before, {:.2f} after, on {} cores\n", load_before,
             load_after, std::thread::hardware_concurrency());
  const nlohmann::json out = {{"rows", rows_json},
                              {"load_average_before", load_before},
                              {"load_average_after", load_after},
                              {"cores", std::thread::hardware_concurrency()}};
  if (!rewardc::bench::WriteJson("ppo_bench", json_path, out)) return 1;
  fmt::print("wrote {}\n", json_path);
  return 0;
}
