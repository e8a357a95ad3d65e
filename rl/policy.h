// A trained policy: the model plus the normalisers it was trained with, and
// the deterministic action used for evaluation.
//
// Consumes: raw policy observations (n x obs_dim, row-major, as VecEnv gives
// them). Produces: the mean action of the Gaussian (n x act_dim); the env
// clamps it to [-1, 1].
#pragma once

#include <span>

#include "rl/actor_critic.h"
#include "rl/normalizer.h"

namespace rewardc::rl {

struct Policy {
  ActorCritic model;
  bool normalize_observations = true;  // observations pass through obs_normalizer first
  RunningNormalizer obs_normalizer;    // (obs_dim) statistics frozen at save time
  bool normalize_values = true;        // the value head predicts normalised values
  RunningNormalizer value_normalizer;  // (1)
};

// Scratch memory for Act; reused while the batch size stays the same.
struct ActScratch {
  Matrix obs;  // (obs_dim x n) normalised observations
  ActorCriticWorkspace ws;
};

// The one path from raw observations to the model's outputs: copies n raw
// observations (n x obs_dim, row-major) into obs (obs_dim x n), normalises
// them with the policy's current statistics, and runs the model on them into
// ws (sized for n). Training keeps obs (the inputs the update will see).
void ForwardObservations(const Policy& policy, std::span<const float> raw_obs, int n,
                         Eigen::Ref<Matrix> obs, ActorCriticWorkspace& ws);

// The value head's output in reward units (after reward scaling).
float ValueFromHead(const Policy& policy, float head);

// Writes the mean action for n observations into actions (n x act_dim).
void Act(const Policy& policy, std::span<const float> obs, int n, std::span<float> actions,
         ActScratch& scratch);

// Writes the value (in reward units, after reward scaling) for n observations.
void Value(const Policy& policy, std::span<const float> obs, int n, std::span<float> values,
           ActScratch& scratch);

}  // namespace rewardc::rl
