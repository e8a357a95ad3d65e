// Scripted quadcopter policies: plain functions from the env's state to the
// next actions, for tests, baselines and `rewardc eval`.
//
// Consumes: a QuadcopterEnv after Reset / Step / ResetDone. Produces: actions
// (num_envs x 4) in [-1, 1]. They read the true state (pos(), rot(), ...),
// not the policy observation, and hold no memory between steps.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sim/quadcopter/quadcopter_env.h"

namespace rewardc::sim {

// A scripted policy: fills actions (num_envs x 4) for the env's current state.
using ScriptedPolicy = void (*)(const QuadcopterEnv& env, std::span<float> actions);

// Gains of the cascaded controller: position -> velocity -> acceleration ->
// thrust and attitude -> body torque -> rotor thrusts (mixing).
struct HoverControllerGains {
  double pos_gain = 1.5;      // 1/s, desired velocity per metre of position error
  double max_speed_xy = 1.5;  // m/s, horizontal desired-velocity limit
  double max_speed_z = 1.0;   // m/s, vertical desired-velocity limit
  double vel_gain = 4.0;      // 1/s, desired acceleration per m/s of velocity error
  double max_tilt = 0.6;      // rad, limit on the commanded tilt from vertical
  double att_gain = 150.0;    // 1/s^2, angular acceleration per rad of attitude error
  double rate_gain = 20.0;    // 1/s, angular acceleration per rad/s of body rate
};

// Every rotor at action 0, i.e. thrust command 0.5: together 0.5 * 1.9 = 0.95
// of the weight, so the copter sinks slowly ("scripted:zero").
void ZeroPolicy(const QuadcopterEnv& env, std::span<float> actions);

// The cascaded PD controller ("scripted:hover"). For kReachTarget it flies to
// target_pos and holds it; for kTrackVelocity it flies at target_vel and holds
// the height target_pos.z. Heading is held at yaw 0.
void HoverPolicy(const QuadcopterEnv& env, std::span<float> actions);
void HoverPolicyWithGains(const QuadcopterEnv& env, const HoverControllerGains& gains,
                          std::span<float> actions);

// The policy registered under a name ("scripted:hover", "scripted:zero"), or
// nullptr when there is none.
ScriptedPolicy FindScriptedPolicy(std::string_view name);
// Every registered name, sorted.
std::vector<std::string> ScriptedPolicyNames();

}  // namespace rewardc::sim
