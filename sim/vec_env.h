// A batch of environments stepped together: the interface between the
// simulators (sim/) and training / evaluation (rl/).
//
// Consumes: actions in [-1, 1]^act_dim per env. Produces: the policy's
// observation vector per env, the task's named observables (runtime layout,
// read by the reward), and per-env termination / time-out flags.
//
// Step protocol (one control step):
//   1. Step(actions)  advances every env; fills policy_obs(), observables(),
//                     terminated(), truncated() for the post-step state.
//   2. the caller evaluates the reward on observables(), and for truncated
//      envs may read policy_obs() to bootstrap from the value.
//   3. ResetDone()    resets the envs flagged terminated or truncated, and
//                     refreshes their policy_obs() / observables().
// Every env draws its randomisation from its own generator, seeded from the
// Reset seed and the env index, so results do not depend on thread count.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "runtime/obs_layout.h"

namespace rewardc::sim {

class VecEnv {
 public:
  virtual ~VecEnv() = default;

  virtual int num_envs() const = 0;
  virtual int obs_dim() const = 0;  // length of the policy observation vector
  virtual int act_dim() const = 0;  // length of the action vector
  virtual double control_dt() const = 0;  // seconds of simulated time per Step
  virtual int max_episode_steps() const = 0;

  // Layout of the named observables (the task's declared observables).
  virtual const runtime::ObsLayout& layout() const = 0;

  // Resets every env; env i seeds its generator from (seed, i).
  virtual void Reset(uint64_t seed) = 0;
  // actions: (num_envs x act_dim), row-major, each value in [-1, 1] (clamped).
  virtual void Step(std::span<const float> actions) = 0;
  // Resets the envs whose terminated or truncated flag is set.
  virtual void ResetDone() = 0;

  // (num_envs x obs_dim), row-major, normalised for the policy.
  virtual std::span<const float> policy_obs() const = 0;
  // Named observables for the reward and the STL monitors.
  virtual const runtime::ObsBatch& observables() const = 0;
  // (num_envs): 1 where the episode ended by failure / success / time-out.
  virtual std::span<const uint8_t> terminated() const = 0;
  virtual std::span<const uint8_t> truncated() const = 0;
  // (num_envs): control steps taken in the current episode.
  virtual std::span<const int> episode_step() const = 0;

  // The robot's scripted controllers, for tests, baselines and `rewardc eval
  // --policy scripted:NAME`: their names with the prefix ("scripted:hover"),
  // sorted. They read the true state, not the policy observation.
  virtual std::vector<std::string> ScriptedPolicyNames() const { return {}; }
  // Fills actions (num_envs x act_dim) with the named controller's actions for
  // the current state. Returns false, leaving actions alone, for a name that
  // is not one of ScriptedPolicyNames().
  virtual bool ScriptedActions(std::string_view /*name*/, std::span<float> /*actions*/) const {
    return false;
  }
};

}  // namespace rewardc::sim
