#include "sim/pendulum/pendulum.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

namespace rewardc::sim {
namespace {

uint64_t SplitMix64(uint64_t& state) {
  state += 0x9E3779B97F4A7C15ULL;
  uint64_t z = state;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// Uniform in [lo, hi) from an env's generator.
double Uniform(uint64_t& state, double lo, double hi) {
  const double u = static_cast<double>(SplitMix64(state) >> 11) * 0x1.0p-53;
  return lo + (hi - lo) * u;
}

}  // namespace

double WrapAngle(double angle) {
  const double two_pi = 2.0 * std::numbers::pi;
  double wrapped = std::fmod(angle + std::numbers::pi, two_pi);
  if (wrapped < 0.0) wrapped += two_pi;  // fmod keeps the sign; Python's % floors
  return wrapped - std::numbers::pi;
}

PendulumEnv::PendulumEnv(const PendulumOptions& options) : options_(options) {
  assert(options.num_envs >= 1 && "a batch holds at least one env");
  theta_field_ = layout_.Add("theta", 1);
  theta_dot_field_ = layout_.Add("theta_dot", 1);
  action_field_ = layout_.Add("action", 1);
  const int n = options.num_envs;
  theta_.assign(n, 0.0);
  theta_dot_.assign(n, 0.0);
  rng_.assign(n, 0);
  policy_obs_.assign(static_cast<size_t>(n) * 3, 0.0f);
  observables_ = runtime::ObsBatch(&layout_, n);
  terminated_.assign(n, 0);
  truncated_.assign(n, 0);
  episode_step_.assign(n, 0);
  Reset(0);
}

void PendulumEnv::Reset(uint64_t seed) {
  for (int i = 0; i < num_envs(); ++i) {
    // each env's stream depends only on (seed, i)
    uint64_t mix = seed * 0xD1B54A32D192ED03ULL + static_cast<uint64_t>(i);
    rng_[i] = SplitMix64(mix);
    ResetEnv(i);
  }
}

void PendulumEnv::ResetEnv(int env) {
  theta_[env] = Uniform(rng_[env], -std::numbers::pi, std::numbers::pi);
  theta_dot_[env] = Uniform(rng_[env], -1.0, 1.0);
  terminated_[env] = 0;
  truncated_[env] = 0;
  episode_step_[env] = 0;
  WriteObservations(env, theta_[env], theta_dot_[env], 0.0);
}

void PendulumEnv::SetState(int env, double theta, double theta_dot) {
  theta_[env] = theta;
  theta_dot_[env] = theta_dot;
  WriteObservations(env, theta, theta_dot, 0.0);
}

void PendulumEnv::WriteObservations(int env, double theta, double theta_dot, double torque) {
  // the policy sees the post-step state whatever the observable timing
  float* obs = &policy_obs_[static_cast<size_t>(env) * 3];
  obs[0] = static_cast<float>(std::cos(theta_[env]));
  obs[1] = static_cast<float>(std::sin(theta_[env]));
  obs[2] = static_cast<float>(theta_dot_[env]);
  observables_.Component(theta_field_, 0)[env] = WrapAngle(theta);
  observables_.Component(theta_dot_field_, 0)[env] = theta_dot;
  observables_.Component(action_field_, 0)[env] = torque;
}

void PendulumEnv::Step(std::span<const float> actions) {
  assert(static_cast<int>(actions.size()) == num_envs() && "one action per env");
  const PendulumOptions& o = options_;
  for (int i = 0; i < num_envs(); ++i) {
    const double a = std::clamp(static_cast<double>(actions[i]), -1.0, 1.0);
    const double torque = a * o.max_torque;
    const double th = theta_[i];
    const double thdot = theta_dot_[i];
    // semi-implicit Euler, exactly as Pendulum-v1
    double new_thdot = thdot + (3.0 * o.gravity / (2.0 * o.length) * std::sin(th) +
                                3.0 / (o.mass * o.length * o.length) * torque) *
                                   o.dt;
    new_thdot = std::clamp(new_thdot, -o.max_speed, o.max_speed);
    theta_[i] = th + new_thdot * o.dt;
    theta_dot_[i] = new_thdot;
    episode_step_[i] += 1;
    terminated_[i] = 0;
    truncated_[i] = episode_step_[i] >= o.max_episode_steps ? 1 : 0;
    if (o.gym_timing) {
      WriteObservations(i, th, thdot, torque);
    } else {
      WriteObservations(i, theta_[i], theta_dot_[i], torque);
    }
  }
}

void PendulumEnv::ResetDone() {
  for (int i = 0; i < num_envs(); ++i) {
    if (terminated_[i] || truncated_[i]) ResetEnv(i);
  }
}

PendulumGymReward::PendulumGymReward(const runtime::ObsLayout& layout)
    : names_{"angle", "velocity", "effort"},
      theta_field_(layout.Find("theta").value()),
      theta_dot_field_(layout.Find("theta_dot").value()),
      action_field_(layout.Find("action").value()) {}

void PendulumGymReward::Evaluate(const runtime::ObsBatch& obs, std::span<double> rewards,
                                 std::span<double> components) {
  const int n = obs.size();
  std::span<const double> th = obs.Component(theta_field_, 0);
  std::span<const double> thdot = obs.Component(theta_dot_field_, 0);
  std::span<const double> u = obs.Component(action_field_, 0);
  for (int e = 0; e < n; ++e) {
    const double angle = -th[e] * th[e];
    const double velocity = -0.1 * thdot[e] * thdot[e];
    const double effort = -0.001 * u[e] * u[e];
    rewards[e] = angle + velocity + effort;
    if (!components.empty()) {
      components[e] = angle;
      components[n + e] = velocity;
      components[2 * n + e] = effort;
    }
  }
}

}  // namespace rewardc::sim
