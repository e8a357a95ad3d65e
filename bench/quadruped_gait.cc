// quadruped_gait: what a trained gait does to the feet and the ground at a
// given physics step: how deep the feet press into the ground, how fast they
// land, how often the base hits the ground. A standing robot
// (bench/quadruped_physics) lands no foot; a running one lands a foot every
// few control steps, which is where a longer physics step could show (a
// foot travels further into the ground before the contact sees it).
//
// Consumes: an output path, a task (id or .toml path), a policy file
// (rewardc train's policy.bin) and optionally the physics steps per control
// step (default: the task's), the trials (default 100) and the reset seed
// (default 12345). Produces: one line of figures on stdout and the same as
// JSON. Each trial is one episode of the deterministic policy (the mean
// action, as `rewardc eval` runs it) from the task's reset, all trials in one
// batch on one thread:
//   deepest         the deepest foot penetration of any physics step (m);
//   trial mean      the mean over trials of each trial's deepest one (m);
//   p99             the 99th percentile of the per-control-step deepest
//                   penetration, over the control steps with a foot in
//                   contact (m);
//   > 5 mm, > 10 mm the share of those control steps deeper than that;
//   landing speed   a foot's downward speed (its centre's drop over the
//                   control step, divided by the step) in the control step
//                   in which it touches the ground after a step without
//                   contact: mean and largest (m/s);
//   base contacts   trials that ended with the base touching the ground;
//   ended early     trials that ended before the time limit (base contact,
//                   the task's safe box, divergence);
//   vx              the base's forward speed averaged over all steps (m/s),
//                   to see that the gait is the one trained;
//   us / step       CPU microseconds per control step and env.
//
//   build/bench/quadruped_gait out.json quadruped/running runs/x/policy.bin [substeps]
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "bench/bench_json.h"
#include "rl/policy.h"
#include "rl/policy_file.h"
#include "sim/quadruped/quadruped.h"
#include "sim/quadruped/quadruped_env.h"
#include "tasks/task_spec.h"

namespace {

namespace q = rewardc::sim::quadruped;

double CpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

int Usage() {
  fmt::print(stderr,
             "usage: quadruped_gait OUT.json TASK POLICY [PHYSICS_SUBSTEPS] [TRIALS] [SEED]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4 || argc > 7) return Usage();
  const std::string out_path = argv[1];
  const std::string task = argv[2];
  const std::string policy_path = argv[3];
  const int substeps = argc > 4 ? std::atoi(argv[4]) : 0;
  const int trials = argc > 5 ? std::atoi(argv[5]) : 100;
  const unsigned long long seed = argc > 6 ? std::strtoull(argv[6], nullptr, 10) : 12345ULL;
  if (argc > 4 && substeps < 1) return Usage();
  if (trials < 1) return Usage();

  rewardc::tasks::LoadResult loaded = rewardc::tasks::LoadTask(task);
  if (!loaded.spec) {
    fmt::print(stderr, "quadruped_gait: cannot load task {}\n", task);
    for (const auto& e : loaded.errors) fmt::print(stderr, "  {}\n", e.message);
    return 1;
  }
  rewardc::tasks::TaskSpec spec = *loaded.spec;
  if (substeps > 0) spec.env["physics_substeps"] = static_cast<double>(substeps);
  std::vector<std::string> errors;
  std::unique_ptr<q::QuadrupedEnv> env =
      q::MakeQuadrupedEnv(spec, {.num_envs = trials, .num_threads = 1}, &errors);
  if (!env) {
    fmt::print(stderr, "quadruped_gait: task {} does not fit the quadruped\n", task);
    for (const std::string& e : errors) fmt::print(stderr, "  {}\n", e);
    return 1;
  }
  auto policy = rewardc::rl::LoadPolicy(policy_path);
  if (!policy) {
    fmt::print(stderr, "quadruped_gait: {}\n", policy.error());
    return 1;
  }
  const q::QuadrupedModel& model = env->model();
  const double control_dt = env->control_dt();

  env->Reset(seed);
  std::vector<float> actions(static_cast<size_t>(trials) * q::kActDim);
  rewardc::rl::ActScratch scratch;
  std::vector<uint8_t> active(trials, 1);
  std::vector<double> trial_deepest(trials, 0.0);
  std::vector<double> contact_depths;  // per control step with a foot in contact
  std::vector<double> landing_speeds;
  std::vector<double> prev_foot_z(static_cast<size_t>(trials) * q::kNumLegs);
  for (size_t k = 0; k < prev_foot_z.size(); ++k) prev_foot_z[k] = env->foot_pos()[k * 3 + 2];
  int base_contacts = 0, ended_early = 0;
  double vx_sum = 0.0;
  long steps = 0;
  const double cpu_start = CpuSeconds();
  for (int remaining = trials; remaining > 0;) {
    rewardc::rl::Act(*policy, env->policy_obs(), trials, actions, scratch);
    env->Step(actions);
    for (int i = 0; i < trials; ++i) {
      if (!active[i]) continue;
      ++steps;
      vx_sum += env->linvel()[i * 3];
      const double depth = env->max_penetration()[i];
      trial_deepest[i] = std::max(trial_deepest[i], depth);
      if (depth > 0.0) contact_depths.push_back(depth);
      for (int leg = 0; leg < q::kNumLegs; ++leg) {
        double& before = prev_foot_z[i * q::kNumLegs + leg];
        const double now = env->foot_pos()[(i * q::kNumLegs + leg) * 3 + 2];
        if (before > model.foot_radius && now <= model.foot_radius) {
          landing_speeds.push_back((before - now) / control_dt);
        }
        before = now;
      }
      if (env->terminated()[i] || env->truncated()[i]) {
        active[i] = 0;
        --remaining;
        if (env->terminated()[i]) ++ended_early;
        if (env->base_contact()[i]) ++base_contacts;
      }
    }
    // finished envs restart; their outputs are ignored from here on
    env->ResetDone();
  }
  const double cpu = CpuSeconds() - cpu_start;

  auto mean = [](const std::vector<double>& v) {
    double s = 0.0;
    for (double x : v) s += x;
    return v.empty() ? 0.0 : s / static_cast<double>(v.size());
  };
  auto share_above = [](const std::vector<double>& v, double t) {
    if (v.empty()) return 0.0;
    return static_cast<double>(std::count_if(v.begin(), v.end(), [t](double x) { return x > t; })) /
           static_cast<double>(v.size());
  };
  std::vector<double> sorted = contact_depths;
  std::sort(sorted.begin(), sorted.end());
  const double p99 = sorted.empty() ? 0.0 : sorted[(sorted.size() - 1) * 99 / 100];
  const double deepest = *std::max_element(trial_deepest.begin(), trial_deepest.end());
  const double landing_max = landing_speeds.empty()
                                 ? 0.0
                                 : *std::max_element(landing_speeds.begin(), landing_speeds.end());

  fmt::print(
      "{} substeps {} (h = 1/{:.0f} s), {} foot contacts, {} trials: deepest {:.2f} mm, trial mean "
      "{:.2f} mm, "
      "p99 {:.2f} mm, > 5 mm {:.1f}%, > 10 mm {:.2f}%, landing speed mean {:.2f} max {:.2f} m/s "
      "({} landings), base contacts {}, ended early {}, vx {:.2f} m/s, {:.0f} us/step\n",
      spec.id, env->substeps(), 1.0 / env->physics_dt(),
      env->config().speculative_contacts ? "speculative" : "penetrating", trials, 1e3 * deepest,
      1e3 * mean(trial_deepest), 1e3 * p99, 100.0 * share_above(contact_depths, 0.005),
      100.0 * share_above(contact_depths, 0.010), mean(landing_speeds), landing_max,
      landing_speeds.size(), base_contacts, ended_early, vx_sum / static_cast<double>(steps),
      1e6 * cpu / static_cast<double>(steps));

  const nlohmann::json doc = {
      {"benchmark", "quadruped_gait"},
      {"task", spec.id},
      {"policy", policy_path},
      {"physics_substeps", env->substeps()},
      {"physics_dt", env->physics_dt()},
      {"foot_contacts", env->config().speculative_contacts ? "speculative" : "penetrating"},
      {"trials", trials},
      {"seed", seed},
      {"deepest_penetration_m", deepest},
      {"mean_trial_deepest_penetration_m", mean(trial_deepest)},
      {"p99_contact_step_penetration_m", p99},
      {"share_contact_steps_above_5mm", share_above(contact_depths, 0.005)},
      {"share_contact_steps_above_10mm", share_above(contact_depths, 0.010)},
      {"landings", landing_speeds.size()},
      {"mean_landing_speed_m_s", mean(landing_speeds)},
      {"max_landing_speed_m_s", landing_max},
      {"base_contact_trials", base_contacts},
      {"ended_early_trials", ended_early},
      {"mean_forward_speed_m_s", vx_sum / static_cast<double>(steps)},
      {"cpu_seconds", cpu},
      {"control_steps", steps}};
  if (!rewardc::bench::WriteJson("quadruped_gait", out_path, doc)) return 1;
  return 0;
}
