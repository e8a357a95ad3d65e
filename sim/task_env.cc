#include "sim/task_env.h"

#include <vector>

#include "sim/arm/arm_env.h"
#include "sim/quadcopter/quadcopter_env.h"
#include "sim/quadruped/quadruped_env.h"

namespace rewardc::sim {
namespace {

// "the task's [env] section does not fit the <robot>:" and one line per problem.
std::string FitError(const std::string& robot, const std::vector<std::string>& errors) {
  std::string text = "the task's [env] section does not fit the " + robot + ":";
  for (const std::string& e : errors) text += "\n  " + e;
  return text;
}

}  // namespace

base::Expected<std::unique_ptr<VecEnv>> MakeTaskEnv(const tasks::TaskSpec& task, int num_envs,
                                                    int threads) {
  std::vector<std::string> errors;
  std::unique_ptr<VecEnv> env;
  if (task.robot == "quadcopter") {
    env = MakeQuadcopterEnv(task, {.num_envs = num_envs, .num_threads = threads}, &errors);
  } else if (task.robot == "manipulator") {
    env = arm::MakeArmEnv(task, {.num_envs = num_envs, .num_threads = threads}, &errors);
  } else if (task.robot == "quadruped") {
    env =
        quadruped::MakeQuadrupedEnv(task, {.num_envs = num_envs, .num_threads = threads}, &errors);
  } else {
    return base::Unexpected(
        "no simulator for the " + task.robot +
        " robot (the quadcopter, quadruped and manipulator tasks are simulated)");
  }
  if (!env) return base::Unexpected(FitError(task.robot, errors));
  return env;
}

}  // namespace rewardc::sim
