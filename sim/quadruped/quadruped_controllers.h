// Scripted quadruped policies: plain functions from the env's state to the
// next actions, for tests, baselines and `rewardc eval`.
//
// Consumes: a QuadrupedEnv after Reset / Step / ResetDone. Produces: actions
// (num_envs x 12) in [-1, 1]. They read the true state, not the policy
// observation, and hold no memory between steps.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sim/quadruped/quadruped_env.h"

namespace rewardc::sim::quadruped {

// A scripted policy: fills actions (num_envs x 12) for the env's current state.
using ScriptedPolicy = void (*)(const QuadrupedEnv& env, std::span<float> actions);

// The PD drives hold the default standing pose ("scripted:stand"): with
// offset actions that is action 0; with incremental actions, the step that
// brings the targets back to the default angles.
void StandPolicy(const QuadrupedEnv& env, std::span<float> actions);

// Every joint limp ("scripted:zero"): the drives are off for the next step
// (QuadrupedEnv::SetLimpForNextStep), so the robot collapses under its weight.
// The actions are 0.
void ZeroPolicy(const QuadrupedEnv& env, std::span<float> actions);

// The policy registered under a name ("scripted:stand", "scripted:zero"), or
// nullptr when there is none.
ScriptedPolicy FindScriptedPolicy(std::string_view name);
// Every registered name, sorted.
std::vector<std::string> ScriptedPolicyNames();

}  // namespace rewardc::sim::quadruped
