#include "cli/task_env.h"

#include "sim/quadcopter_env.h"

namespace rewardc::cli {

std::unique_ptr<sim::VecEnv> MakeTaskEnv(const tasks::TaskSpec& task, int num_envs, int threads, std::string* error) {
  if (task.robot != "quadcopter") {
    *error = "no simulator for the " + task.robot + " robot yet (the quadcopter tasks are simulated)";
    return nullptr;
  }
  sim::QuadcopterEnvOptions options;
  options.num_envs = num_envs;
  options.num_threads = threads;
  std::vector<std::string> errors;
  std::unique_ptr<sim::VecEnv> env = sim::MakeQuadcopterEnv(task, options, &errors);
  if (!env) {
    *error = "the task's [env] section does not fit the quadcopter:";
    for (const std::string& e : errors) *error += "\n  " + e;
  }
  return env;
}

}  // namespace rewardc::cli
