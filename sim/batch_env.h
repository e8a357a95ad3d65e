// The batch plumbing every ODE robot of sim/ shares: a VecEnv whose envs are
// independent and stepped one by one from a thread pool.
//
// Consumes: from the robot (a class deriving from BatchEnv) how to reset and
// step one env, and its observation and action sizes. Produces: the VecEnv
// protocol (Reset, Step, ResetDone over the thread pool), per-env generators
// seeded from (seed, env index), the output buffers (policy observation,
// named observables, termination / time-out flags, episode step counters)
// and the truncation rule: an episode that did not fail is truncated once
// it has taken max_episode_steps control steps.
//
// A robot fills the layout with AddObservable and then calls
// AllocateObservables in its constructor, and ends the constructor with
// Reset(0) (a base class cannot call the robot's overrides while it is being
// built). ResetEnv and StepEnv run on pool threads, several envs at once:
// each touches only env i's data, so the results do not depend on the
// thread count.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "base/rng.h"
#include "base/thread_pool.h"
#include "runtime/obs_layout.h"
#include "sim/env_config.h"
#include "sim/vec_env.h"

namespace rewardc::sim {

// The sizes a robot gives its batch.
struct BatchEnvShape {
  int num_envs = 1;           // batch size (at least 1 is used)
  int num_threads = 1;        // threads stepping the batch (the caller counts as one)
  int obs_dim = 0;            // length of the policy observation vector
  int act_dim = 0;            // length of the action vector
  double control_dt = 0.0;    // seconds of simulated time per Step
  int max_episode_steps = 0;  // control steps after which an episode is truncated
};

// Draws out (3) uniformly from x, y and z, in that order: a start or target
// position or velocity of a robot's reset.
inline void DrawPoint(base::Rng& rng, const Interval& x, const Interval& y, const Interval& z,
                      double out[3]) {
  out[0] = rng.Uniform(x.lo, x.hi);
  out[1] = rng.Uniform(y.lo, y.hi);
  out[2] = rng.Uniform(z.lo, z.hi);
}

class BatchEnv : public VecEnv {
 public:
  ~BatchEnv() override;

  BatchEnv(const BatchEnv&) = delete;
  BatchEnv& operator=(const BatchEnv&) = delete;

  // VecEnv
  int num_envs() const final { return n_; }
  int obs_dim() const final { return obs_dim_; }
  int act_dim() const final { return act_dim_; }
  double control_dt() const final { return control_dt_; }
  int max_episode_steps() const final { return max_episode_steps_; }
  const runtime::ObsLayout& layout() const final { return layout_; }
  // Seeds env i's generator from (seed, i), then resets every env.
  void Reset(uint64_t seed) final;
  // actions: (num_envs x act_dim); row i goes to StepEnv(i, ...).
  void Step(std::span<const float> actions) override;
  // Resets the flagged envs (which clears their flags); the others keep
  // their state and generators.
  void ResetDone() final;
  std::span<const float> policy_obs() const final { return policy_obs_; }
  const runtime::ObsBatch& observables() const final { return obs_; }
  std::span<const uint8_t> terminated() const final { return terminated_; }
  std::span<const uint8_t> truncated() const final { return truncated_; }
  std::span<const int> episode_step() const final { return episode_step_; }

 protected:
  explicit BatchEnv(const BatchEnvShape& shape);

  // Puts env i in a fresh episode's start state, drawing from rng(i), and
  // writes its outputs. The flags and the step counter are already cleared.
  virtual void ResetEnv(int i) = 0;
  // Advances env i by one control step with its row of actions (act_dim
  // values, not yet clamped) and writes its outputs. Returns whether the
  // episode failed (terminated); the step counter and truncation follow.
  virtual bool StepEnv(int i, const float* action) = 0;

  // Adds a named observable of dim components to the layout and returns its
  // first component's offset (for PutObservable).
  int AddObservable(const std::string& name, int dim);
  // Sizes the observables for the layout; call once, after the last
  // AddObservable.
  void AllocateObservables();
  // Writes dim values of env i to the observable at offset (nothing for an
  // offset < 0, an observable the task did not declare). Component-major:
  // component k of env i sits at (offset + k) * num_envs + i.
  void PutObservable(int offset, int i, const double* values, int dim) {
    if (offset < 0) return;
    double* d = obs_.data().data();
    for (int k = 0; k < dim; ++k) d[static_cast<size_t>(offset + k) * n_ + i] = values[k];
  }
  // Env i's row of the policy observation (obs_dim values).
  float* policy_obs_row(int i) { return &policy_obs_[static_cast<size_t>(i) * obs_dim_]; }
  // Env i's generator: ResetEnv and StepEnv of env i draw only from it.
  base::Rng& rng(int i) { return rngs_[i]; }

  // Stops the pool's workers. A robot whose destructor frees per-env
  // physics calls it first, so that no worker outlives the worlds.
  void StopWorkers() { pool_.reset(); }

  // The scripted-controller lookup every robot does: runs policy (a robot's
  // FindScriptedPolicy result) on env, or returns false when it is null.
  template <typename Env>
  static bool RunScripted(void (*policy)(const Env&, std::span<float>), const Env& env,
                          std::span<float> actions) {
    if (policy == nullptr) return false;
    policy(env, actions);
    return true;
  }

 private:
  void ResetOne(int i);

  const int n_;
  const int obs_dim_;
  const int act_dim_;
  const double control_dt_;
  const int max_episode_steps_;
  runtime::ObsLayout layout_;

  std::vector<base::Rng> rngs_;  // (n) per-env randomness
  std::unique_ptr<base::ThreadPool> pool_;

  std::vector<float> policy_obs_;    // (n x obs_dim)
  runtime::ObsBatch obs_;            // (layout total_dim x n), component-major
  std::vector<uint8_t> terminated_;  // (n)
  std::vector<uint8_t> truncated_;   // (n)
  std::vector<int> episode_step_;    // (n)
};

}  // namespace rewardc::sim
