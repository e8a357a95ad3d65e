// Test support: the quadcopter hovering task's goals and a few metrics,
// written by hand as signal functions (what the compiler will produce from
// the task file's formulas and expressions).
//   Goal 1: eventually[0, 7](0.2 - |copter_pos - target_pos| >= 0)
//   Goal 2: always[0, 7]((copter_pos.z - 0.5 >= 0) and (5 - copter_pos.z >= 0))
//   metrics: distance_to_target (mean), height (max), action_norm (mean)
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "eval/evaluate.h"
#include "runtime/obs_layout.h"
#include "runtime/stl.h"
#include "sim/quadcopter/quadcopter_env.h"
#include "tasks/task_spec.h"

namespace rewardc::eval::testing_support {

inline tasks::TaskSpec LoadHovering() {
  tasks::LoadResult loaded = tasks::LoadTask("quadcopter/hovering");
  EXPECT_TRUE(loaded.errors.empty());
  return *loaded.spec;
}

inline std::unique_ptr<sim::QuadcopterEnv> MakeHoveringEnv(const tasks::TaskSpec& spec,
                                                           int num_envs, int num_threads) {
  std::vector<std::string> errors;
  auto env =
      sim::MakeQuadcopterEnv(spec, {.num_envs = num_envs, .num_threads = num_threads}, &errors);
  EXPECT_TRUE(errors.empty());
  return env;
}

inline int Field(const sim::VecEnv& env, const char* name) {
  const std::optional<int> field = env.layout().Find(name);
  EXPECT_TRUE(field.has_value()) << name;
  return field.value_or(0);
}

// |a - b| per env for two vec3 fields.
inline void Distance(const runtime::ObsBatch& obs, int a, int b, std::span<double> out) {
  for (size_t e = 0; e < out.size(); ++e) {
    double sq = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double d = obs.Component(a, k)[e] - obs.Component(b, k)[e];
      sq += d * d;
    }
    out[e] = std::sqrt(sq);
  }
}

inline std::vector<EvalGoal> HoveringGoals(const sim::VecEnv& env) {
  const int pos = Field(env, "copter_pos"), target = Field(env, "target_pos");
  EvalGoal reach{.name = "Goal 1"};
  runtime::AddEventually(&reach.formula, 0.0, 7.0, runtime::AddPredicate(&reach.formula, 0));
  reach.signals.push_back(
      MakeSignal([pos, target](const runtime::ObsBatch& obs, std::span<double> out) {
        Distance(obs, pos, target, out);
        for (double& x : out) x = 0.2 - x;
      }));
  EvalGoal band{.name = "Goal 2"};
  runtime::AddAlways(&band.formula, 0.0, 7.0,
                     runtime::AddAnd(&band.formula, runtime::AddPredicate(&band.formula, 0),
                                     runtime::AddPredicate(&band.formula, 1)));
  band.signals.push_back(MakeSignal([pos](const runtime::ObsBatch& obs, std::span<double> out) {
    const std::span<const double> z = obs.Component(pos, 2);
    for (size_t e = 0; e < out.size(); ++e) out[e] = z[e] - 0.5;
  }));
  band.signals.push_back(MakeSignal([pos](const runtime::ObsBatch& obs, std::span<double> out) {
    const std::span<const double> z = obs.Component(pos, 2);
    for (size_t e = 0; e < out.size(); ++e) out[e] = 5.0 - z[e];
  }));
  return {reach, band};
}

inline std::vector<EvalMetric> HoveringMetrics(const sim::VecEnv& env) {
  const int pos = Field(env, "copter_pos"), target = Field(env, "target_pos");
  const int actions = Field(env, "actions");
  std::vector<EvalMetric> metrics;
  metrics.push_back(
      {.name = "distance_to_target",
       .value = MakeSignal([pos, target](const runtime::ObsBatch& obs, std::span<double> out) {
         Distance(obs, pos, target, out);
       })});
  metrics.push_back(
      {.name = "height",
       .value = MakeSignal([pos](const runtime::ObsBatch& obs, std::span<double> out) {
         const std::span<const double> z = obs.Component(pos, 2);
         std::copy(z.begin(), z.end(), out.begin());
       }),
       .aggregate = tasks::MetricAggregate::kMax});
  metrics.push_back(
      {.name = "action_norm",
       .value = MakeSignal([actions](const runtime::ObsBatch& obs, std::span<double> out) {
         for (size_t e = 0; e < out.size(); ++e) {
           double sq = 0.0;
           for (int k = 0; k < 4; ++k)
             sq += obs.Component(actions, k)[e] * obs.Component(actions, k)[e];
           out[e] = std::sqrt(sq);
         }
       })});
  return metrics;
}

}  // namespace rewardc::eval::testing_support
