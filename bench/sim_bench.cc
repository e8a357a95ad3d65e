// Steps per second of the simulated envs (quadcopter, quadruped, manipulator)
// on one core.
//
// Consumes: an optional output path (default sim_bench.json) and an optional
// task prefix that keeps only the matching rows (e.g. "arm/"). Produces: a
// table on stdout and the same numbers as JSON. Each case steps a batch of
// N envs (on one thread unless the row says otherwise) with a fixed policy
// for a fixed number of control steps, resetting finished envs as training
// would. "steps" counts env steps (one control step of one env); the
// "hover" rows include the scripted policy's own cost; the manipulator rows
// ("arm/<task>") step random actions, redrawn every 30 steps so that the arm
// keeps moving and the ball meets the tool; the quadruped rows
// ("quadruped/<task>") stand ("stand", the PD drives holding the default
// pose) or fall and reset ("zero", limp joints), with the [env] settings of
// the shipped task file (tasks/quadruped/<task>.toml) unless the row sets
// its physics step or foot contacts. "substeps" is the physics steps per
// control step of each row, "contacts" the quadruped's foot contacts
// (spec: speculative, pen: penetrating only). steps/s/core divides by wall time
// times threads; steps/cpu-s by the process's CPU time, which a machine
// shared with other work does not inflate.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "base/rng.h"
#include "bench/bench_json.h"
#include "sim/arm/arm.h"
#include "sim/arm/arm_env.h"
#include "sim/quadcopter/quadcopter.h"
#include "sim/quadcopter/quadcopter_controllers.h"
#include "sim/quadcopter/quadcopter_env.h"
#include "sim/quadruped/quadruped.h"
#include "sim/quadruped/quadruped_controllers.h"
#include "sim/quadruped/quadruped_env.h"
#include "tasks/task_spec.h"

namespace {

struct Case {
  std::string task;    // "hovering" | "wind_field" | "velocity_tracking" | "arm/<task>" |
                       // "quadruped/<task>"
  std::string policy;  // "zero" | "hover" (the hover policy's own cost included) | "random" |
                       // "stand"
  int num_envs = 1;
  int num_threads = 1;
  int physics_substeps = 0;  // quadruped: physics steps per control step (0: the task's)
  int speculative = -1;      // quadruped: foot contacts, 1 speculative, 0 not, -1 the task's
};

struct Result {
  Case c;
  int physics_substeps = 0;    // physics steps per control step of the env that ran
  std::string contacts = "-";  // the quadruped's foot contacts ("spec" or "pen")
  long steps = 0;
  double seconds = 0.0;
  double cpu_seconds = 0.0;  // the process's CPU time over the same span
  // env steps per second of one core's time
  double steps_per_second() const { return steps / (seconds * c.num_threads); }
};

double CpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Runs `run(steps)` once to warm up (a twentieth of the steps) and then for
// control_steps, timing the second call by the clock and by CPU time.
template <class Run>
Result TimeSteps(const Case& c, int control_steps, const Run& run) {
  run(std::max(1, control_steps / 20));  // warm-up
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = CpuSeconds();
  run(control_steps);
  Result r;
  r.cpu_seconds = CpuSeconds() - cpu_start;
  // per core: wall time times the threads that stepped (steps_per_second)
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.c = c;
  r.steps = static_cast<long>(control_steps) * c.num_envs;
  return r;
}

rewardc::sim::arm::ArmTaskConfig ArmConfigFor(const std::string& task) {
  if (task == "arm/ball_balancing") return rewardc::sim::arm::BalancingConfig();
  if (task == "arm/ball_pushing") return rewardc::sim::arm::PushingConfig();
  return rewardc::sim::arm::CatchingConfig();
}

Result RunArm(const Case& c) {
  using rewardc::sim::arm::kArmActDim;
  rewardc::sim::arm::ArmEnv env(rewardc::sim::arm::ArmModel{}, ArmConfigFor(c.task),
                                {.num_envs = c.num_envs, .num_threads = c.num_threads});
  env.Reset(1);
  std::vector<float> actions(static_cast<size_t>(c.num_envs) * kArmActDim, 0.0f);
  rewardc::base::Rng rng(7);
  const int control_steps = std::max(300, 600'000 / c.num_envs);
  auto run = [&](int steps) {
    for (int s = 0; s < steps; ++s) {
      if (s % 30 == 0) {
        for (float& a : actions) a = static_cast<float>(rng.Uniform(-1.0, 1.0));
      }
      env.Step(actions);
      env.ResetDone();
    }
  };
  Result r = TimeSteps(c, control_steps, run);
  r.physics_substeps = ArmConfigFor(c.task).substeps;
  return r;
}

rewardc::sim::QuadcopterTaskConfig ConfigFor(const std::string& task) {
  if (task == "wind_field") return rewardc::sim::WindFieldConfig();
  if (task == "velocity_tracking") return rewardc::sim::VelocityTrackingConfig();
  return rewardc::sim::HoveringConfig();
}

// The [env] settings of the shipped task file, so that the bench measures
// what training runs; exits if the file does not load or fit.
rewardc::sim::quadruped::QuadrupedTaskConfig QuadrupedConfigFor(const std::string& task) {
  namespace q = rewardc::sim::quadruped;
  const rewardc::tasks::LoadResult loaded = rewardc::tasks::LoadTask(task);
  std::vector<std::string> errors;
  q::QuadrupedTaskConfig config;
  if (loaded.spec) config = q::ConfigFromSpec(*loaded.spec, &errors);
  if (!loaded.spec || !errors.empty()) {
    fmt::print(stderr, "sim_bench: task {} does not load or fit the quadruped\n", task);
    for (const auto& e : loaded.errors) fmt::print(stderr, "  {}\n", e.message);
    for (const std::string& e : errors) fmt::print(stderr, "  {}\n", e);
    std::exit(1);
  }
  return config;
}

Result RunQuadruped(const Case& c) {
  namespace q = rewardc::sim::quadruped;
  q::QuadrupedTaskConfig config = QuadrupedConfigFor(c.task);
  if (c.physics_substeps > 0) config.physics_substeps = c.physics_substeps;
  if (c.speculative >= 0) config.speculative_contacts = c.speculative == 1;
  q::QuadrupedEnv env(q::QuadrupedModel{}, config,
                      {.num_envs = c.num_envs, .num_threads = c.num_threads});
  env.Reset(1);
  std::vector<float> actions(static_cast<size_t>(c.num_envs) * q::kActDim, 0.0f);
  const q::ScriptedPolicy policy = c.policy == "zero" ? &q::ZeroPolicy : &q::StandPolicy;
  // about 100,000 env steps per case (the quadruped costs some 100 us a step)
  const int control_steps = std::max(100, 100'000 / c.num_envs);
  auto run = [&](int steps) {
    for (int s = 0; s < steps; ++s) {
      policy(env, actions);
      env.Step(actions);
      env.ResetDone();
    }
  };
  Result r = TimeSteps(c, control_steps, run);
  r.physics_substeps = config.physics_substeps;
  r.contacts = config.speculative_contacts ? "spec" : "pen";
  return r;
}

Result Run(const Case& c) {
  if (c.task.starts_with("arm/")) return RunArm(c);
  if (c.task.starts_with("quadruped/")) return RunQuadruped(c);
  using rewardc::sim::kQuadcopterActDim;
  rewardc::sim::QuadcopterEnv env(rewardc::sim::QuadcopterModel{}, ConfigFor(c.task),
                                  {.num_envs = c.num_envs, .num_threads = c.num_threads});
  env.Reset(1);
  std::vector<float> actions(static_cast<size_t>(c.num_envs) * kQuadcopterActDim, 0.0f);
  const bool hover = c.policy == "hover";
  // enough work for a stable figure: about two million env steps per case
  const int control_steps = std::max(200, 2'000'000 / c.num_envs);
  auto run = [&](int steps) {
    for (int s = 0; s < steps; ++s) {
      if (hover) rewardc::sim::HoverPolicy(env, actions);
      env.Step(actions);
      env.ResetDone();
    }
  };
  Result r = TimeSteps(c, control_steps, run);
  r.physics_substeps = rewardc::sim::QuadcopterModel{}.substeps;
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string out_path = argc > 1 ? argv[1] : "sim_bench.json";
  const std::string only = argc > 2 ? argv[2] : "";
  std::vector<Case> cases;
  for (int n : {1, 64, 1024}) {
    cases.push_back({"hovering", "zero", n});
    cases.push_back({"hovering", "hover", n});
  }
  cases.push_back({"wind_field", "hover", 1024});
  cases.push_back({"velocity_tracking", "hover", 1024});
  // the same batch split over two threads (per-core figure, so ideal scaling
  // keeps it equal to the one-thread row)
  cases.push_back({"hovering", "zero", 1024, 2});
  // the manipulator (goal: 50,000 steps/s/core for catching and balancing)
  for (const char* task : {"arm/ball_catching", "arm/ball_balancing", "arm/ball_pushing"}) {
    cases.push_back({task, "random", 128});
  }
  cases.push_back({"arm/ball_catching", "random", 128, 2});
  // the quadruped (goal: 10,000 steps per second per core)
  for (int n : {1, 64, 256}) cases.push_back({"quadruped/running", "stand", n});
  cases.push_back({"quadruped/running", "zero", 256});
  cases.push_back({"quadruped/velocity_tracking", "stand", 256});
  cases.push_back({"quadruped/walking_to_target", "stand", 256});
  cases.push_back({"quadruped/running", "stand", 256, 2});
  // the same standing batch at one and at two physics steps per control step
  // (1/60 s and 1/120 s), with and without speculative foot contacts
  // (docs/quadruped.md compares them)
  for (int substeps : {1, 2}) {
    for (int speculative : {1, 0}) {
      cases.push_back({"quadruped/running", "stand", 256, 1, substeps, speculative});
    }
  }

  fmt::print("{:<28} {:<7} {:>6} {:>8} {:>9} {:>9} {:>12} {:>14} {:>10} {:>12}\n", "task", "policy",
             "envs", "threads", "substeps", "contacts", "env steps", "steps/s/core", "ns/step",
             "steps/cpu-s");
  nlohmann::json rows = nlohmann::json::array();
  for (const Case& c : cases) {
    if (!c.task.starts_with(only)) continue;
    const Result r = Run(c);
    const double sps = r.steps_per_second();
    const double cpu_sps = r.steps / r.cpu_seconds;
    fmt::print("{:<28} {:<7} {:>6} {:>8} {:>9} {:>9} {:>12} {:>14.0f} {:>10.1f} {:>12.0f}\n",
               c.task, c.policy, c.num_envs, c.num_threads, r.physics_substeps, r.contacts, r.steps,
               sps, 1e9 / sps, cpu_sps);
    rows.push_back({{"task", c.task},
                    {"policy", c.policy},
                    {"num_envs", c.num_envs},
                    {"threads", c.num_threads},
                    {"physics_substeps", r.physics_substeps},
                    {"foot_contacts", r.contacts},
                    {"env_steps", r.steps},
                    {"seconds", r.seconds},
                    {"cpu_seconds", r.cpu_seconds},
                    {"steps_per_cpu_second", cpu_sps},
                    {"steps_per_second_per_core", sps}});
  }
  const rewardc::sim::QuadcopterModel model;
  nlohmann::json doc = {{"benchmark", "sim_bench"},
                        {"env", "quadcopter"},
                        {"physics_substeps", model.substeps},
                        {"control_hz", 100.0},
                        {"goal_steps_per_second_per_core", 500000},
                        {"arm_physics_substeps",
                         {{"ball_catching", rewardc::sim::arm::CatchingConfig().substeps},
                          {"ball_balancing", rewardc::sim::arm::BalancingConfig().substeps},
                          {"ball_pushing", rewardc::sim::arm::PushingConfig().substeps}}},
                        {"arm_control_hz", 60.0},
                        {"arm_goal_steps_per_second_per_core", 50000},
                        {"quadruped_physics_steps_per_control_step",
                         QuadrupedConfigFor("quadruped/running").physics_substeps},
                        {"quadruped_goal_steps_per_second_per_core", 10000},
                        {"results", rows}};
  if (!rewardc::bench::WriteJson("sim_bench", out_path, doc)) return 1;
  fmt::print("wrote {}\n", out_path);
  return 0;
}
