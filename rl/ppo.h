// Proximal policy optimisation on a VecEnv with a RewardFunction, after
// skrl's PPO (docs/upstream.md §5).
//
// Consumes: a VecEnv, the reward to train on, a PpoConfig and a random
// generator. Produces: a Policy, a TrainSummary and a LearningCurve.
//
// One iteration: collect rollout_steps steps of every env (reward evaluated
// on the whole batch after each step), compute GAE, then run
// learning_epochs passes of mini_batches shuffled minibatches, each one Adam
// step on the clipped surrogate + scaled (clipped) value loss - entropy
// bonus, with the gradient norm clipped. After each epoch the learning rate
// follows skrl's KL-adaptive rule. With anneal_lr the step size decays
// linearly to the end of the run (AnnealFactor).
//
// Where this differs from skrl, on purpose:
//  - time-outs bootstrap from the value of the final observation (skrl's
//    Isaac wrapper reports time-outs as terminations);
//  - observation statistics are updated during the rollout, before each
//    step's observations are used, so the stored log-probabilities match
//    the inputs the update sees (skrl updates them in the first epoch);
//  - the value normaliser is updated with the returns only, and values and
//    returns are then normalised with the same statistics.
//
// Determinism: the run is a function of (config, generator state, env). A
// minibatch gradient is computed in fixed chunks of grad_chunk_size samples
// whose sums are added in chunk order, so the thread count changes only the
// speed.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "base/rng.h"
#include "base/status.h"
#include "rl/actor_critic.h"
#include "rl/policy.h"
#include "rl/train_report.h"
#include "runtime/reward.h"
#include "sim/vec_env.h"

namespace rewardc::rl {

struct PpoConfig {
  // rollout
  int64_t total_steps = 1'000'000;  // env steps to train for, summed over envs
  int rollout_steps = 32;           // steps per env between updates (skrl `rollouts`)
  double reward_scale = 1.0;        // rewards are multiplied by this before GAE
  // advantage estimation
  double gamma = 0.99;   // discount factor
  double lambda = 0.95;  // GAE lambda
  // update
  int learning_epochs = 8;          // passes over each rollout
  int mini_batches = 4;             // minibatches per pass; must divide rollout_steps * num_envs
  double learning_rate = 3e-4;      // initial Adam step size
  double ratio_clip = 0.2;          // surrogate clip epsilon
  bool clip_values = true;          // clip predicted values around the rollout's values
  double value_clip = 0.2;          // half-width of that clip, in normalised value units
  double value_loss_scale = 1.0;    // weight of the value loss
  double entropy_loss_scale = 0.0;  // weight of the entropy bonus (0 = off)
  double grad_norm_clip = 1.0;      // max global gradient norm (0 = off)
  double kl_early_stop = 0.0;       // stop an epoch's minibatches above this KL (0 = off)
  // KL-adaptive learning rate (skrl KLAdaptiveRL)
  bool kl_adaptive_lr = true;   // adapt the learning rate after each epoch
  double kl_threshold = 0.008;  // target KL divergence
  double kl_factor = 2.0;       // act when KL leaves [threshold / factor, threshold * factor]
  double lr_factor = 1.5;       // multiply or divide the rate by this
  double min_lr = 1e-6;         // lower bound on the rate
  double max_lr = 1e-2;         // upper bound on the rate
  // Linear decay of the step size over the run, by AnnealFactor: of the rate
  // itself without the KL-adaptive rule (CleanRL's anneal_lr), of the KL
  // target (kl_threshold) with it. (Scaling the rate under the KL rule would
  // be undone by the rule: it raises the rate until the KL is back on target.)
  bool anneal_lr = false;
  // preprocessing
  bool normalize_observations = true;  // running mean / std of policy observations
  bool normalize_values = true;        // running mean / std of value targets
  // model
  NetworkConfig network;  // widths, activation, shared trunk, initial log σ
  // execution
  int num_threads = 1;        // threads for the minibatch gradient (results do not depend on it)
  int grad_chunk_size = 128;  // samples per gradient task, fixed for determinism
  // reporting
  double report_fraction = 0.2;    // final part of training the summary averages over
  ConvergenceOptions convergence;  // see train_report.h
};

// The first invalid field, or Ok. With num_envs > 0 also checks that the
// minibatches divide the rollout.
base::Status ValidatePpoConfig(const PpoConfig& config, int num_envs = 0);

// The step-size factor of update `iteration` (0-based) of `iterations`: 1
// without anneal_lr; with it 1 - iteration / iterations, from 1 for the first
// update down to 1 / iterations for the last.
double AnnealFactor(const PpoConfig& config, int iteration, int iterations);

// Reported after every iteration (e.g. for a progress bar).
struct TrainProgress {
  int iteration = 0;            // 1-based
  int iterations = 0;           // planned
  int64_t step = 0;             // env steps so far
  int64_t total_steps = 0;      // planned
  double episode_reward = 0.0;  // latest curve value (NaN before the first episode ends)
  double episode_length = 0.0;
  double learning_rate = 0.0;
  double policy_loss = 0.0;  // means over the iteration's minibatches
  double value_loss = 0.0;
  double kl = 0.0;
  double clip_fraction = 0.0;  // share of samples whose ratio was clipped
  double elapsed_seconds = 0.0;
  const Policy* policy = nullptr;  // the current policy, valid during the call only
};
using ProgressCallback = std::function<void(const TrainProgress&)>;

struct TrainResult {
  Policy policy;
  TrainSummary summary;
  LearningCurve curve;
};

// Trains a policy, or says why the settings do not fit the env. A training
// whose rewards turn non-finite still returns (the summary counts them).
base::Expected<TrainResult> Train(sim::VecEnv& env, runtime::RewardFunction& reward,
                                  const PpoConfig& config, base::Rng& rng,
                                  const ProgressCallback& progress = {});

}  // namespace rewardc::rl
