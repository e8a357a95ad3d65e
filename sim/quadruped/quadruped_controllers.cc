#include "sim/quadruped/quadruped_controllers.h"

#include <algorithm>
#include <cassert>

namespace rewardc::sim::quadruped {
namespace {

struct NamedPolicy {
  const char* name;
  ScriptedPolicy policy;
};

constexpr NamedPolicy kPolicies[] = {
    {"scripted:stand", &StandPolicy},
    {"scripted:zero", &ZeroPolicy},
};

}  // namespace

void StandPolicy(const QuadrupedEnv& env, std::span<float> actions) {
  assert(actions.size() == static_cast<size_t>(env.num_envs()) * kActDim);
  const QuadrupedTaskConfig& config = env.config();
  if (config.action_mode == ActionMode::kOffset) {
    std::fill(actions.begin(), actions.end(), 0.0f);
    return;
  }
  // incremental: step the targets back towards the default angles
  const QuadrupedModel& model = env.model();
  for (int i = 0; i < env.num_envs(); ++i) {
    for (int j = 0; j < kNumJoints; ++j) {
      const double error = model.DefaultAngle(j) - env.joint_target()[i * kNumJoints + j];
      actions[i * kActDim + j] =
          static_cast<float>(std::clamp(error / config.action_scale, -1.0, 1.0));
    }
  }
}

void ZeroPolicy(const QuadrupedEnv& env, std::span<float> actions) {
  assert(actions.size() == static_cast<size_t>(env.num_envs()) * kActDim);
  env.SetLimpForNextStep(true);
  std::fill(actions.begin(), actions.end(), 0.0f);
}

ScriptedPolicy FindScriptedPolicy(std::string_view name) {
  for (const NamedPolicy& p : kPolicies) {
    if (name == p.name) return p.policy;
  }
  return nullptr;
}

std::vector<std::string> ScriptedPolicyNames() {
  std::vector<std::string> names;
  for (const NamedPolicy& p : kPolicies) names.emplace_back(p.name);
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace rewardc::sim::quadruped
