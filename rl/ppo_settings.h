// A task's PPO settings: the [ppo] section of a task file read into a
// PpoConfig, plus the number of envs the settings were tuned with.
//
// Consumes: a TaskSpec's [ppo] ValueMap (or single key = value settings, e.g.
// from a command line). Produces: TaskPpoSettings, or an error message that
// names the offending key. Every reward of a task trains with the same
// settings (the paper tunes them once, on the manual reward).
//
// Keys are the PpoConfig field names (total_steps, rollout_steps, gamma, ...);
// the fields of its nested structs go by their own names:
//   network:      hidden ([w1, w2, ...]), activation ("tanh" | "elu" | "relu"),
//                 shared (bool), initial_log_std (number)
//   convergence:  smoothing_fraction, band_fraction, tail_fraction
// and one key that is not a PpoConfig field:
//   num_envs      envs stepped together (the batch size of the rollout)
// Integer fields take whole numbers, booleans take true / false.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "base/status.h"
#include "rl/ppo.h"
#include "tasks/task_spec.h"

namespace rewardc::rl {

struct TaskPpoSettings {
  PpoConfig config;    // the PPO hyperparameters
  int num_envs = 256;  // envs per rollout step
};

// Sets one key, or says why not (unknown key, wrong type, not a whole
// number, unknown activation).
base::Status SetPpoField(std::string_view key, const tasks::Value& value,
                         TaskPpoSettings* settings);

// Applies every key of values over *settings, in key order, stopping at the
// first error.
base::Status ApplyPpoValues(const tasks::ValueMap& values, TaskPpoSettings* settings);

// Reads spec.ppo over defaults and validates the result (ValidatePpoConfig
// with num_envs, and num_envs >= 1). Errors name the task file.
base::Expected<TaskPpoSettings> ReadPpoConfig(const tasks::TaskSpec& spec,
                                              const TaskPpoSettings& defaults = {});

// Every key with its current value: the inverse of ApplyPpoValues, for
// reports and JSON.
tasks::ValueMap PpoValues(const TaskPpoSettings& settings);

// The key names SetPpoField accepts, sorted.
std::vector<std::string> PpoFieldNames();

// Reads the text of a `key=value` setting: `true` / `false`, a number, a
// list `[a, b, ...]` of numbers, otherwise the text itself as a string.
tasks::Value ParsePpoValueText(std::string_view text);

}  // namespace rewardc::rl
