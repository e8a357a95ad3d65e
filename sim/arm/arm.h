// The 7-joint arm (a Franka Emika Panda): constant model data, forward
// kinematics, the joint drive, and the task settings read from [env].
//
// Consumes: a task spec's [env] section (ConfigFromSpec). Produces: the
// constants and functions the batched env (sim/arm/arm_env.h), the scenes
// (sim/arm/arm_scenes.h) and the scripted controllers
// (sim/arm/arm_controllers.h) share. Nothing here changes while an env runs.
//
// Frames. World: z up, gravity along -z, the arm's base at base_pos facing
// +x (the upstream tasks place the base at x = 0.3 .. 0.6 with a 180° yaw;
// their positions are moved into this frame by the task files). Joint i
// turns about the z axis of link frame i (modified Denavit-Hartenberg, as
// in Craig's convention and the Panda's data sheet). The tool-centre point
// (TCP) sits between the fingertips, 0.1034 m beyond the flange, its z axis
// pointing out of the hand and its y axis along the fingers' opening.
//
// How the arm moves. The arm is integrated kinematically: each joint follows
// its drive's target through the drive law below, within the speed and
// torque limits, and the links are not ODE bodies. Only the ball is a
// dynamic body; the tool is an ODE kinematic body moved along the arm's
// forward kinematics, so the ball feels the tool's motion but not the other
// way round; in the table scene the env stops the arm at the table and the
// ground (sim/arm/arm_env.h, "Blocking"). Why, and how far this matches the upstream's dynamic arm,
// is in docs/fidelity-arm.md ("Kinematic arm").
#pragma once

#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "sim/env_config.h"
#include "tasks/task_spec.h"

namespace rewardc::sim::arm {

inline constexpr int kArmJoints = 7;
inline constexpr int kArmActDim = kArmJoints;  // one target increment per joint

using JointVector = std::array<double, kArmJoints>;

// Constants of the Panda. Sources in brackets:
//   [FE]   Franka Emika, Panda data sheet / FCI documentation ("Robot and
//          interface specifications": DH parameters, joint position, speed
//          and torque limits), as reproduced in the MuJoCo Menagerie model
//          franka_emika_panda/panda.xml and the IsaacGymEnvs URDF
//          franka_panda.urdf (docs/robots-and-budgets.md, "Franka Panda";
//          docs/upstream-implementations.md section 3.1)
//   [UP]   the paper's upstream tasks (ai-cps benchmark, Franka.py and
//          Franka_Ball_*.py), docs/upstream-implementations.md section 3.1
//   [EST]  an estimate of ours, explained where it is used
struct ArmModel {
  // Modified DH parameters of joints 1..7 [FE]: link i's frame is reached
  // from link i-1's by Rot_x(alpha) Trans_x(a) Rot_z(q) Trans_z(d).
  JointVector dh_a = {0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088};           // m
  JointVector dh_d = {0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0};              // m
  JointVector dh_alpha = {0.0,         -M_PI / 2.0, M_PI / 2.0, M_PI / 2.0,  // rad
                          -M_PI / 2.0, M_PI / 2.0,  M_PI / 2.0};
  double flange_d = 0.107;      // m, link 7 to the flange along its z [FE]
  double hand_yaw = -M_PI / 4;  // rad, the hand is mounted turned -45° about the flange z [FE]
  double tcp_d = 0.1034;        // m, flange to the point between the fingertips [FE]

  // Joint position limits [FE].
  JointVector q_min = {-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973};  // rad
  JointVector q_max = {2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973};        // rad
  // Joint speed limits [FE], which the upstream drives also enforce [UP].
  JointVector qd_max = {2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61};  // rad/s
  // Joint torque limits [FE], the drives' max_force upstream [UP].
  JointVector tau_max = {87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0};  // N m

  // Position drives [UP]: torque = kp (target - q) - kd qd, per joint.
  double drive_kp = 400.0;  // N m / rad
  double drive_kd = 80.0;   // N m s / rad
  // Actions move the targets [UP]: target += action_scale * dt * a, dt the
  // control period (7.5 rad/s at |a| = 1, i.e. 0.125 rad per 60 Hz step).
  double action_scale = 7.5;  // rad/s per unit action

  // Inertia each drive moves, about its own axis, in the upstream start
  // pose [EST]: the outboard links' masses [FE: 0.63, 4.97, 0.65, 3.23, 3.59,
  // 1.23, 1.67, hand 0.73 kg] at their centres' distances from the axis
  // (e.g. joint 2: about 12 kg at 0.3 to 0.7 m). With kd = 80 the drives are
  // overdamped or, at joint 2, near critical (damping ratio 1.2), so their
  // motion is set mostly by kp / kd = 5 / s; docs/fidelity-arm.md measures
  // how much these estimates matter.
  JointVector drive_inertia = {0.6, 2.8, 0.3, 1.4, 0.08, 0.05, 0.01};  // kg m^2

  double gravity = 9.81;  // m/s^2 [UP]
};

// A rigid transform: rotation (row-major 3 x 3) and translation.
struct Frame {
  std::array<double, 9> r = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // (3 x 3) row-major
  std::array<double, 3> p = {0, 0, 0};                    // m

  Frame operator*(const Frame& b) const;
  // The point x (3) in this frame, expressed in the parent frame.
  std::array<double, 3> Apply(const std::array<double, 3>& x) const;
  Frame Inverse() const;
  // Column k of the rotation: this frame's axis k in the parent frame.
  std::array<double, 3> Axis(int k) const { return {r[k], r[3 + k], r[6 + k]}; }
};

// Frames of the arm for one joint configuration, in the world frame.
struct ArmPose {
  std::array<Frame, kArmJoints> joint{};  // link frame i; joint i turns about its z axis
  Frame tcp{};                            // the point between the fingertips
};

// Forward kinematics with the base at base_pos (no base rotation).
void ForwardKinematics(const ArmModel& model, const std::array<double, 3>& base_pos,
                       const JointVector& q, ArmPose* pose);

// The geometric Jacobian of the TCP, (6 x 7) row-major: rows 0..2 the linear
// velocity, rows 3..5 the angular velocity, per unit joint rate.
void TcpJacobian(const ArmPose& pose, std::array<double, 6 * kArmJoints>* jacobian);

// One joint's drive over one physics step of h seconds, integrated
// implicitly (stable for any h): the drive torque kp (target - q) - kd qd,
// taken at the end of the step, is clamped to tau_max; the speed to qd_max;
// the position to [q_min, q_max] (a joint that reaches a stop halts there).
void StepJointDrive(const ArmModel& model, int joint, double target, double h, double* q,
                    double* qd);

// Which scene a task uses; set by which tool settings its [env] gives.
enum class ArmScene {
  kBasket,  // ball catching: an open-topped box held level (container_*)
  kPlate,   // ball balancing: a round tray held level (tray_*)
  kTable,   // ball pushing: a table with a hole, pushed with the gripper (table_*)
};

// Settings of one manipulator task, from the task file's [env] section.
// Defaults are the upstream values of the scene; see the scene's Config.
struct ArmTaskConfig {
  ArmScene scene = ArmScene::kBasket;
  double control_hz = 60.0;      // policy steps per simulated second [UP]
  double episode_seconds = 5.0;  // 300 steps at 60 Hz [UP]
  int substeps = 2;              // physics steps per control step (upstream: 2, 120 Hz)
  std::array<double, 3> base_pos = {0.0, 0.0, 0.0};                   // m
  JointVector start_q = {0.0, -0.872, 0.0, -2.0, 0.0, 2.618, 0.785};  // rad [UP]
  double start_q_noise = 0.0;  // rad, uniform per joint at reset (pushing: 0.125 [UP])

  // The tool, rigidly held by the hand. In the start pose (start_q, without
  // noise) its reference point is at tool_nominal_pos and its axes are the
  // world's (level, opening up): the basket's inner floor centre, or the
  // tray's top-surface centre. The table scene has no tool: the gripper
  // itself pushes.
  std::array<double, 3> tool_nominal_pos = {0.35, 0.0, 0.88};  // m
  double container_inner_half_width = 0.035;  // m, inner half-width of the square basket [UP]
  double container_wall_height = 0.10;        // m, above the floor [UP]
  double container_wall_thickness = 0.005;    // m [UP]
  double container_floor_thickness = 0.02;    // m [UP]
  double tray_radius = 0.23;                  // m [UP]
  double tray_thickness = 0.02;               // m [UP]

  // The table (kTable), axis-aligned boxes standing on the ground. The top
  // covers table_top_x x table_top_y at table_top_z, except the hole
  // hole_x x hole_y, whose floor is at hole_floor_z; beyond the hole a rim
  // of table_rim m closes the table [UP: the table asset's back frame].
  double table_top_z = 0.4;                            // m
  Interval table_top_x = {0.3, 0.9};                   // m, the solid top before the hole
  Interval table_top_y = {-0.4, 0.4};                  // m
  Interval hole_x = {0.9, 1.15};                       // m
  Interval hole_y = {-0.15, 0.15};                     // m
  double hole_floor_z = 0.3;                           // m
  double table_rim = 0.15;                             // m
  std::array<double, 3> hole_pos = {1.025, 0.0, 0.3};  // m, the hole_pos observable

  // The ball.
  double ball_radius = 0.01;      // m
  double ball_mass = 0.001;       // kg
  double ball_friction = 1.0;     // Coulomb coefficient against tool, table, ground
  double ball_restitution = 0.0;  // bounce; 0 as upstream's default material
  // catching: thrown at the arm at 1 m/s from 1.1 m in front of it, 1.5 m up [UP]
  Interval ball_start_x = {1.05, 1.15};   // m
  Interval ball_start_y = {-0.05, 0.05};  // m
  Interval ball_start_z = {1.5, 1.5};     // m
  Interval ball_start_vx = {-1.0, -1.0};  // m/s
  Interval ball_start_vy = {0.0, 0.0};    // m/s
  Interval ball_start_vz = {0.0, 0.0};    // m/s

  // Termination: the ball's centre below this height, or farther than this
  // from the tool's reference point (kUnbounded: never).
  double terminate_ball_z_below = 0.02;                    // m
  double terminate_ball_tool_distance_above = kUnbounded;  // m
  // Also when the arm (the tool or a link) touches the ground, i.e. comes
  // within kGroundTouchGap of it (sim/arm/arm_scenes.h), as a robot that
  // hits the floor is stopped. Not upstream's: catching sets it, because a
  // basket resting on the ground holds the ball above upstream's z < 0.02
  // (docs/fidelity-arm.md, "Blocking").
  bool terminate_arm_touching_ground = false;

  // Names of the observables the task declares, in declaration order, then
  // of its evaluation-only signals; the env fills exactly these (see
  // ArmObservableDim for the known ones).
  std::vector<std::string> observables;

  double control_dt() const { return 1.0 / control_hz; }
  double physics_dt() const { return control_dt() / substeps; }
  int max_episode_steps() const {
    return static_cast<int>(std::lround(episode_seconds * control_hz));
  }
};

// The three tasks of the paper with the values of the shipped task files.
ArmTaskConfig CatchingConfig();
ArmTaskConfig BalancingConfig();
ArmTaskConfig PushingConfig();

// Dimension of a named observable (or evaluation-only signal) the arm env
// can fill, or 0 if the name is unknown. Known: ball_pos, ball_vel,
// ball_angvel, ball_start_pos (3, where the ball was placed at reset); tool_pos (3) and tool_rot
// (4, w x y z) under the scene's names container_pos / container_rot (basket), tray_pos / tray_rot
// (plate); gripper_pos (3, the TCP); hole_pos (3); joint_pos, joint_vel, actions (7).
int ArmObservableDim(std::string_view name);

// Reads a task's [env] section. The scene follows from the tool keys: any
// container_* key makes a basket, tray_* a plate, table_* / hole_* a table;
// keys of two scenes, or of none, are an error. Keys (all optional; the
// scene's defaults as above):
//   control_hz, episode_seconds, physics_substeps           number
//   arm_base_pos                                            [x, y, z]
//   arm_start_q                                             7 numbers, within the joint limits
//   arm_start_q_noise                                       number >= 0
//   container_nominal_pos, container_inner_half_width, container_wall_height
//   tray_nominal_pos, tray_radius
//   table_top_z, table_top_x, table_top_y, hole_x, hole_y, hole_floor_z, hole_pos
//   ball_radius, ball_mass, ball_friction, ball_restitution  number
//   ball_start_x, ball_start_y, ball_start_z                [lo, hi]
//   ball_start_vx, ball_start_vy, ball_start_vz             [lo, hi]
//   ball_start_vel                                          [vx, vy, vz] (fixed)
//   terminate_ball_z_below, terminate_ball_tool_distance_above  number
//   terminate_arm_touching_ground                           true / false
// Problems (an unknown key, a wrong type or length, a value outside its
// range, an unknown observable) are appended to *errors, if given, and the
// default is kept.
ArmTaskConfig ConfigFromSpec(const tasks::TaskSpec& spec,
                             std::vector<std::string>* errors = nullptr);

}  // namespace rewardc::sim::arm
