// The quadcopter: constant model data, task settings, and rotor mixing.
//
// Consumes: a task spec's [env] section (ConfigFromSpec). Produces: the
// constants the batched env (sim/quadcopter/quadcopter_env.h) and the scripted
// controllers (sim/quadcopter/quadcopter_controllers.h) share. Nothing here changes
// while an env runs; the mutable state lives in QuadcopterEnv.
//
// Frames. World: z up, gravity along -z. Body: x forward, y left, z up
// through the rotor discs; rotors push along body +z. The four rotors sit at
// the ends of two crossed arms (X configuration), numbered clockwise seen
// from above starting front-right, as on the Crazyflie:
//   0 front-right (+x, -y)   1 back-right (-x, -y)
//   2 back-left   (-x, +y)   3 front-left (+x, +y)
// Diagonal rotors spin the same way, so their drag torques have equal sign.
#pragma once

#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "sim/env_config.h"
#include "tasks/task_spec.h"

namespace rewardc::sim {

inline constexpr int kQuadcopterActDim = 4;  // one thrust command per rotor

// Unit directions of the rotors in the body xy-plane, times sqrt(2): the
// rotor i sits at arm_length / sqrt(2) * (kRotorDirX[i], kRotorDirY[i]).
inline constexpr std::array<double, 4> kRotorDirX = {1.0, -1.0, -1.0, 1.0};
inline constexpr std::array<double, 4> kRotorDirY = {-1.0, -1.0, 1.0, 1.0};
// Sign of each rotor's reaction (drag) torque about body +z per unit thrust.
inline constexpr std::array<double, 4> kRotorSpin = {-1.0, 1.0, -1.0, 1.0};

// How a rotor's thrust is oriented in the world (QuadcopterModel::thrust_frame).
enum class ThrustFrame {
  kBodyZ,        // R e_z: along the body z axis
  kTransposedR,  // R^T e_z: upstream's rotation of the thrust, applied at the rotor
};

// Physical constants of a Crazyflie-2-class quadcopter. Sources in brackets:
//   [OIGE]  OmniIsaacGymEnvs crazyflie.py, the paper's upstream task
//           (docs/upstream.md §4.2)
//   [OD]    OmniDrones crazyflie.yaml, quoted in the same section
//   [GPD]   gym-pybullet-drones cf2x.urdf (utiasDSL), whose coefficients come
//           from the published Crazyflie 2.0 system identification
//   [CF]    Bitcraze Crazyflie 2.x geometry: 92 mm between diagonal motors
struct QuadcopterModel {
  double mass = 0.028;            // kg, take-off mass [OIGE]
  double inertia_xx = 1.4e-5;     // kg m^2, roll axis [OD]
  double inertia_yy = 1.4e-5;     // kg m^2, pitch axis [OD]
  double inertia_zz = 2.17e-5;    // kg m^2, yaw axis [OD]
  double arm_length = 0.046;      // m, centre of mass to rotor axis: 92 mm / 2 [CF]
  double gravity = 9.81;          // m/s^2, as in [OIGE]
  double thrust_to_weight = 1.9;  // all four rotors at full command vs weight [OIGE]
  // Yaw (rotor drag) torque per newton of thrust. [OIGE] applies each rotor's
  // thrust as a force at the rotor and no reaction torque, so yaw is neither
  // controlled nor disturbed there, and here by default. A real Crazyflie's
  // k_m / k_f is 7.94e-12 / 3.16e-10 = 0.0251 m [GPD]; with the weak yaw
  // damping below, that torque let small thrust imbalances spin policies up
  // to hundreds of rad/s (docs/fidelity.md). A task may set it ([env]).
  double yaw_torque_per_thrust = 0.0;  // m
  // Time constant of the first-order lag on the normalised rotor speed,
  // discretised exactly. [OIGE] filters the speed with a per-step gain
  // 4 dt / 0.15 = 0.267 at dt = 0.01, which amounts to a time constant of
  // -0.01 / ln(1 - 0.04 / 0.15) = 0.03224 s: the same gain per control step
  // here, split over the substeps. (Until 2026-12-18 this was 0.15 / 4 =
  // 0.0375 s, motors about 14 % slower than upstream's; docs/fidelity.md.)
  double motor_time_constant = 0.03224;  // s
  // Thrust noise: each control step the rotor's thrust fraction is perturbed
  // by command * noise * N(0, 1), as in [OIGE] (there one draw is shared by
  // all envs; here each env draws its own).
  double thrust_noise = 0.01;
  // Linear aerodynamic drag, force = -linear_drag * v (world frame). [OIGE]
  // has none (its PhysX bodies keep the default linear damping of zero), and
  // neither has the default here. [GPD]'s optional drag model gives 9.1785e-7
  // N per (rpm m/s) per rotor, about 0.05 N s/m at hover: a task may set it
  // ([env]); it damps every translation and makes the wind act like a 2 m/s
  // speed offset (docs/fidelity.md).
  double linear_drag = 0.0;  // N s / m
  // Rotational damping, torque = -angular_drag * omega. A modelling choice
  // (no published value): weak enough (time constant I / c of 7 s to 11 s)
  // that the controller, not the damping, stabilises the attitude.
  double angular_drag = 2e-6;  // N m s / rad
  // Direction of the rotor thrusts. kBodyZ: along the body z axis, R e_z
  // (R the body-to-world rotation), as on a real quadcopter. kTransposedR:
  // along R^T e_z, as [OIGE] applies them: its task rotates the body-frame
  // thrust (0, 0, T) by a matrix whose rows, not columns, are the body axes,
  // i.e. by R^T, and applies the result as a world-frame force at each rotor.
  // For a level copter the two agree; tilted, the horizontal push is mirrored
  // (tilting toward +x pushes toward -x) and no longer turns with the yaw, and
  // unequal rotor thrusts on a tilted copter twist it about body z
  // (docs/fidelity.md). A task may set it ([env] `thrust_frame`).
  ThrustFrame thrust_frame = ThrustFrame::kBodyZ;
  // Physics substeps per control step. Two keep the motor lag and the rotation
  // well resolved at 100 Hz control at little cost.
  int substeps = 2;

  // Thrust of one rotor at full command: 9.81 * 0.028 * 1.9 / 4 = 0.1305 N [OIGE].
  double max_rotor_thrust() const { return gravity * mass * thrust_to_weight / 4.0; }
  // Command in [0, 1] that makes all four rotors together carry the weight.
  double hover_command() const { return 1.0 / thrust_to_weight; }
  // Distance of a rotor from the body x (or y) axis.
  double rotor_offset() const { return arm_length / std::sqrt(2.0); }
};

// What the policy has to achieve.
enum class QuadcopterGoal {
  kReachTarget,    // fly to target_pos and hover there (hovering, wind field)
  kTrackVelocity,  // fly at target_vel while holding the height target_pos.z
};

// Settings of one quadcopter task, from the task file's [env] section.
struct QuadcopterTaskConfig {
  QuadcopterGoal goal = QuadcopterGoal::kReachTarget;
  double control_hz = 100.0;                          // policy steps per simulated second
  double episode_seconds = 7.0;                       // time-out (truncation) after this long
  std::array<double, 3> start_pos = {0.0, 0.0, 1.0};  // m, at rest, level
  // Target position drawn uniformly per episode (for kTrackVelocity only z
  // matters: the height to hold).
  Interval target_x = {-2.0, 2.0};  // m
  Interval target_y = {-2.0, 2.0};  // m
  Interval target_z = {2.0, 2.0};   // m
  // Target velocity drawn uniformly per episode (kTrackVelocity).
  Interval target_vel_x = {0.0, 0.0};  // m/s
  Interval target_vel_y = {0.0, 0.0};  // m/s
  Interval target_vel_z = {0.0, 0.0};  // m/s
  // Leaving this box terminates the episode.
  std::array<double, 3> safe_box_min = {-5.0, -5.0, 0.5};  // m
  std::array<double, 3> safe_box_max = {5.0, 5.0, 5.0};    // m
  bool terminate_when_flipped = true;                      // body z axis pointing below the horizon
  // What the policy sees of the goal: the difference target - copter
  // (relative, as upstream), or the target and the copter's own position
  // side by side (absolute; see quadcopter_env.h for the layout).
  bool absolute_target_obs = false;
  // What the reward's `actions` observable holds: the commands as the rotors
  // get them, clamped to [-1, 1] (default), or the policy's output before the
  // clamp, as upstream's task keeps it (`self.actions` is stored before its
  // clamp; its rewards read that). The physics always uses the clamped command.
  bool raw_actions_observable = false;
  // A constant force on the centre of mass while it is inside the open box
  // wind_region_x * wind_region_y * wind_region_z. Zero force: no wind.
  std::array<double, 3> wind_force = {0.0, 0.0, 0.0};  // N, world frame
  Interval wind_region_x = {-kUnbounded, kUnbounded};  // m
  Interval wind_region_y = {-kUnbounded, kUnbounded};  // m
  Interval wind_region_z = {-kUnbounded, kUnbounded};  // m
  // Names of the observables the task declares, in declaration order; the
  // env fills exactly these (see QuadcopterObservableDim for the known ones).
  std::vector<std::string> observables;

  double control_dt() const { return 1.0 / control_hz; }
  int max_episode_steps() const {
    return static_cast<int>(std::lround(episode_seconds * control_hz));
  }
};

// The three tasks of the paper with the values of the shipped task files,
// each declaring every observable the task's prompt names.
QuadcopterTaskConfig HoveringConfig();
QuadcopterTaskConfig WindFieldConfig();
QuadcopterTaskConfig VelocityTrackingConfig();

// Dimension of a named observable the quadcopter env can fill, or 0 if the
// name is unknown. Known: copter_pos (3), copter_rot (4, w x y z),
// target_pos (3), copter_angvels (3), actions (4), copter_linvels (3),
// target_vel (3).
int QuadcopterObservableDim(std::string_view name);

// Reads a task's [env] section. Keys (all optional; defaults as above):
//   control_hz, episode_seconds                    number
//   start_pos, safe_box_min, safe_box_max          [x, y, z]
//   target_x, target_y, target_z                   [lo, hi]
//   target_vel_x, target_vel_y, target_vel_z       [lo, hi]  (or target_vx, ...)
//   hover_height                                   number (= target_z [h, h])
//   wind_force                                     [fx, fy, fz] in N
//   wind_region_x, wind_region_y, wind_region_z    [lo, hi]
//   wind_x_min, wind_x_max                         numbers (= wind_region_x)
//   policy_target                                  "relative" (default) | "absolute"
//   actions_observable                             "clamped" (default) | "raw"
// and the model keys of ModelFromSpec (read there, accepted here).
// A spec with a target velocity key, or whose id ends in "velocity_tracking",
// is a velocity-tracking task. Problems (an unknown key, a wrong type or
// length, an unknown observable) are appended to *errors, if given, and the default is kept.
QuadcopterTaskConfig ConfigFromSpec(const tasks::TaskSpec& spec,
                                    std::vector<std::string>* errors = nullptr);

// Reads the model constants a task's [env] section may change over `model`
// (the shipped tasks change none; the keys exist so that a study can vary the
// physics one constant at a time, docs/fidelity.md):
//   mass, arm_length, thrust_to_weight, motor_time_constant    number > 0
//   inertia                                                    [xx, yy, zz] > 0
//   yaw_torque_per_thrust, thrust_noise, linear_drag,
//   angular_drag                                               number >= 0
//   thrust_frame                      "body_z" (default) | "transposed" (upstream's)
// Problems are appended to *errors and leave the constant as it was.
QuadcopterModel ModelFromSpec(const tasks::TaskSpec& spec, const QuadcopterModel& model = {},
                              std::vector<std::string>* errors = nullptr);

// Rotor mixing. Forward: per-rotor thrusts (4, N) to the total thrust along
// body z (N) and the body torque (3, N m). Inverse: the rotor thrusts that
// produce a given total thrust and body torque (not clamped to the limits).
void MixForward(const QuadcopterModel& model, const double thrust[4], double* total_thrust,
                double torque[3]);
void MixInverse(const QuadcopterModel& model, double total_thrust, const double torque[3],
                double thrust[4]);

}  // namespace rewardc::sim
