// The simulator for a task's robot, batched.
#pragma once

#include <memory>
#include <string>

#include "sim/vec_env.h"
#include "tasks/task_spec.h"

namespace rewardc::cli {

// A batch of num_envs envs for the task, or null with *error set (for example
// when the task's robot has no simulator yet).
std::unique_ptr<sim::VecEnv> MakeTaskEnv(const tasks::TaskSpec& task, int num_envs, int threads, std::string* error);

}  // namespace rewardc::cli
