// The simulator for a task's robot: the one place that knows which robots
// sim/ can simulate.
//
// Consumes: a loaded task spec (its `robot` and [env] section), a batch size
// and a thread count. Produces: a VecEnv of that robot configured for the
// task, or an error that says why the task's settings do not fit.
#pragma once

#include <memory>
#include <string>

#include "base/status.h"
#include "sim/vec_env.h"
#include "tasks/task_spec.h"

namespace rewardc::sim {

// A batch of num_envs envs for the task, stepped by `threads` threads (the
// results do not depend on it), or an error: the robot has no simulator, or
// the task's [env] section or observables do not fit it (one line per
// problem).
base::Expected<std::unique_ptr<VecEnv>> MakeTaskEnv(const tasks::TaskSpec& task, int num_envs,
                                                    int threads);

}  // namespace rewardc::sim
