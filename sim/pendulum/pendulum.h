// A batch of pendulum swing-up envs with the classic Gym Pendulum-v1 dynamics.
//
// Consumes: torques as actions in [-1, 1] (scaled by max_torque). Produces:
// the policy observation (cos θ, sin θ, θdot) and the named observables
// `theta` (wrapped to [-π, π), 0 is upright), `theta_dot` and `action` (the
// applied torque), all scalars. The env computes no reward: the trainer
// applies a runtime::RewardFunction to observables(). PendulumGymReward below
// is the classic reward written as such a function, for tests and benchmarks.
//
// Timing of the observables. Gym charges the cost of a step on the state the
// torque was applied in. With gym_timing (the default) the observables after
// Step hold that pre-step state and the applied torque, so returns compare
// directly with published Pendulum-v1 numbers; without it they hold the
// state reached, the convention of the robot tasks.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "runtime/obs_layout.h"
#include "runtime/reward.h"
#include "sim/vec_env.h"

namespace rewardc::sim {

struct PendulumOptions {
  int num_envs = 1;             // envs stepped together
  double max_speed = 8.0;       // |θdot| limit, rad/s
  double max_torque = 2.0;      // torque at |action| = 1, N·m
  double dt = 0.05;             // seconds per control step
  double gravity = 10.0;        // m/s²
  double mass = 1.0;            // kg
  double length = 1.0;          // m
  int max_episode_steps = 200;  // time-out (truncation), as Gym's TimeLimit
  bool gym_timing = true;       // observables describe the pre-step state (see above)
};

class PendulumEnv final : public VecEnv {
 public:
  explicit PendulumEnv(const PendulumOptions& options);

  int num_envs() const override { return options_.num_envs; }
  int obs_dim() const override { return 3; }
  int act_dim() const override { return 1; }
  double control_dt() const override { return options_.dt; }
  int max_episode_steps() const override { return options_.max_episode_steps; }
  const runtime::ObsLayout& layout() const override { return layout_; }

  void Reset(uint64_t seed) override;
  void Step(std::span<const float> actions) override;
  void ResetDone() override;

  std::span<const float> policy_obs() const override { return policy_obs_; }
  const runtime::ObsBatch& observables() const override { return observables_; }
  std::span<const uint8_t> terminated() const override { return terminated_; }
  std::span<const uint8_t> truncated() const override { return truncated_; }
  std::span<const int> episode_step() const override { return episode_step_; }

  // Field indices of the observables, for readers that avoid a name lookup.
  int theta_field() const { return theta_field_; }
  int theta_dot_field() const { return theta_dot_field_; }
  int action_field() const { return action_field_; }

  // Sets env i's state directly (tests); refreshes its observations.
  void SetState(int env, double theta, double theta_dot);

 private:
  void ResetEnv(int env);
  void WriteObservations(int env, double theta, double theta_dot, double torque);

  PendulumOptions options_;
  runtime::ObsLayout layout_;
  int theta_field_ = 0;
  int theta_dot_field_ = 0;
  int action_field_ = 0;

  std::vector<double> theta_;        // (num_envs) unwrapped angle, 0 is upright
  std::vector<double> theta_dot_;    // (num_envs)
  std::vector<uint64_t> rng_;        // (num_envs) splitmix64 state per env
  std::vector<float> policy_obs_;    // (num_envs x 3): cos θ, sin θ, θdot
  runtime::ObsBatch observables_;    // theta, theta_dot, action
  std::vector<uint8_t> terminated_;  // (num_envs), always 0: the pendulum never fails
  std::vector<uint8_t> truncated_;   // (num_envs)
  std::vector<int> episode_step_;    // (num_envs)
};

// Wraps an angle to [-π, π), as Gym's angle_normalize.
double WrapAngle(double angle);

// The Pendulum-v1 reward, -(θ² + 0.1 θdot² + 0.001 u²), as three components
// `angle`, `velocity` and `effort` whose sum is the reward.
class PendulumGymReward final : public runtime::RewardFunction {
 public:
  explicit PendulumGymReward(const runtime::ObsLayout& layout);
  const std::vector<std::string>& component_names() const override { return names_; }
  void Evaluate(const runtime::ObsBatch& obs, std::span<double> rewards,
                std::span<double> components) override;

 private:
  std::vector<std::string> names_;
  int theta_field_;
  int theta_dot_field_;
  int action_field_;
};

}  // namespace rewardc::sim
