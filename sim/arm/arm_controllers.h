// Scripted arm policies: plain functions from the env's state to the next
// actions, for tests, baselines and `rewardc eval --policy scripted:NAME`.
//
// Consumes: an ArmEnv after Reset / Step / ResetDone. Produces: actions
// (num_envs x 7) in [-1, 1]. They read the true state (joints, drive
// targets, ball, frames), not the policy observation, and hold no memory
// between steps.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sim/arm/arm_env.h"

namespace rewardc::sim::arm {

// A scripted policy: fills actions (num_envs x 7) for the env's current state.
using ScriptedPolicy = void (*)(const ArmEnv& env, std::span<float> actions);

// Every action 0: the drive targets stay where they are ("scripted:zero").
void ZeroPolicy(const ArmEnv& env, std::span<float> actions);

// Drives the targets back to the episode's start pose and keeps them there
// ("scripted:hold"): the tool stays level where it started, so a ball
// dropped on the tray's centre stays on it.
void HoldPolicy(const ArmEnv& env, std::span<float> actions);

// Gains of the pushing controller: Cartesian goals for the TCP turned into
// joint rates by damped least squares on the TCP Jacobian.
struct PushControllerGains {
  double position_gain = 4.0;     // 1/s, TCP velocity per metre of position error
  double orientation_gain = 3.0;  // 1/s, angular velocity per rad of orientation error
  double move_speed = 0.6;        // m/s, TCP speed limit while moving around the ball
  double push_speed = 0.45;       // m/s, TCP speed limit while pushing
  double damping = 0.05;          // damped-least-squares lambda (m, rad)
  double approach_gap = 0.04;     // m, between the ball and the fingers before the push
  double clearance = 0.1;         // m, above the ball's top while moving around it
  double push_through = 0.08;     // m, the push goal lies this far beyond the ball's centre
};

// The pushing controller ("scripted:push", table scene only): the gripper,
// fingers down, goes to the far side of the ball from the hole above the
// ball, comes down behind it, and pushes it along the line to the hole's
// centre until it drops in.
void PushPolicy(const ArmEnv& env, std::span<float> actions);
void PushPolicyWithGains(const ArmEnv& env, const PushControllerGains& gains,
                         std::span<float> actions);

// The policy registered under a name for a scene, or nullptr when there is
// none ("scripted:push" exists only in the table scene).
ScriptedPolicy FindScriptedPolicy(std::string_view name, ArmScene scene);
// Every name registered for a scene, sorted.
std::vector<std::string> ScriptedPolicyNames(ArmScene scene);

}  // namespace rewardc::sim::arm
