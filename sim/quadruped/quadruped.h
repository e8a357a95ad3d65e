// The quadruped: constant model data of an ANYmal-C-class robot, the task
// settings, and the kinematics both the env and the controllers need.
//
// Consumes: a task spec's [env] section (ConfigFromSpec). Produces: the
// constants the batched env (sim/quadruped/quadruped_env.h) and the scripted
// controllers (sim/quadruped/quadruped_controllers.h) share. Nothing here
// changes while an env runs; the mutable state lives in QuadrupedEnv.
//
// Frames. World: z up, gravity along -z, the robot starts facing +x. Base:
// x forward, y left, z up; its origin lies in the plane of the hip joints,
// midway between them. Every joint axis is given in the frame of the zero
// pose, where all link frames are parallel to the base: hip abduction/
// adduction (HAA) turns about +x, hip and knee flexion/extension (HFE, KFE)
// about +y. Positive HFE swings the foot backwards; positive HAA swings it to
// the left.
//
// Legs, in the upstream order: LF (left front), LH (left hind), RF (right
// front), RH (right hind). The joints are ordered by kind, then leg, as the
// upstream task orders its degrees of freedom: LF_HAA, LH_HAA, RF_HAA,
// RH_HAA, LF_HFE, ..., RH_KFE. Actions and the joint parts of the policy
// observation use that order. The link data below is that of the left front
// leg; the others are its mirror images (x mirrored for the hind legs, y for
// the right ones).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "sim/env_config.h"
#include "tasks/task_spec.h"

namespace rewardc::sim::quadruped {

inline constexpr int kNumLegs = 4;
inline constexpr int kNumJoints = 12;  // three per leg
inline constexpr int kActDim = kNumJoints;
// Bodies of one robot: the base, then hip, thigh and shank of each leg.
inline constexpr int kNumBodies = 1 + 3 * kNumLegs;

enum Leg { kLF = 0, kLH = 1, kRF = 2, kRH = 3 };
enum JointKind { kHaa = 0, kHfe = 1, kKfe = 2 };

// Index of a joint in the joint order.
constexpr int JointIndex(JointKind kind, int leg) { return kind * kNumLegs + leg; }

// Mirror signs of each leg: +1 front / -1 hind, +1 left / -1 right.
inline constexpr std::array<double, kNumLegs> kLegSignX = {1.0, -1.0, 1.0, -1.0};
inline constexpr std::array<double, kNumLegs> kLegSignY = {1.0, 1.0, -1.0, -1.0};

inline constexpr std::array<const char*, kNumJoints> kJointNames = {
    "LF_HAA", "LH_HAA", "RF_HAA", "RH_HAA", "LF_HFE", "LH_HFE",
    "RF_HFE", "RH_HFE", "LF_KFE", "LH_KFE", "RF_KFE", "RH_KFE"};

// One rigid link: mass, centre of mass and inertia about it, in the link's
// frame (the frame of the joint that moves it, parallel to the base in the
// zero pose). Inertia is (Ixx, Iyy, Izz, Ixy, Ixz, Iyz).
struct LinkData {
  double mass = 0.0;                   // kg
  std::array<double, 3> com = {};      // m
  std::array<double, 6> inertia = {};  // kg m^2
};

// How joint position targets become torques. Both were built and measured
// (bench/quadruped_physics, results in docs/quadruped.md); the implicit law
// is the one used: the explicit one rings in a swinging leg at physics steps
// longer than 1/240 s.
enum class DriveMode {
  // tau = kp (q* - q) - kd qdot, computed at the start of each physics step,
  // clamped to the effort limit and the same torque-speed line as the
  // implicit law, added with dJointAddHingeTorque.
  kExplicitPd,
  // ODE's motor row: target velocity (kp / kd)(q* - q) with constraint force
  // mixing 1 / kd and force limit equal to the torque limit, i.e. the same
  // law with the damping evaluated at the end of the step (implicitly).
  kImplicitMotor,
};

// Physical constants of an ANYmal-C-class quadruped. Sources in brackets:
//   [URDF]  the ANYmal C description of the upstream Isaac Gym assets
//           (anymal_c/urdf/anymal_minimal.urdf, as summarised in
//           docs/upstream-implementations.md section 4.1): link masses,
//           inertias and joint offsets, effort 80 N m, velocity 20 rad/s.
//           Each link here lumps the URDF links that are rigidly attached to
//           it (drive housings, shells, sensors, the foot); the lumped mass,
//           centre of mass and inertia were computed from the URDF's
//           inertials with the parallel-axis theorem. The URDF's 1 g dummy
//           links are merged into their parents (they hurt QuickStep).
//   [MJ]    MuJoCo Menagerie anybotics_anymal_c (anymal_c.xml): the base
//           collision box and the HAA limits.
//   [OIGE]  the paper's upstream task (OmniIsaacGymEnvs anymal.py): default
//           joint angles, friction 1.0.
//   [LG]    legged_gym anymal_c_flat: PD gains of a position-controlled
//           ANYmal C (stiffness 80 N m/rad, damping 2), for comparison.
//   [here]  a modelling choice, with its reason next to it.
struct QuadrupedModel {
  double gravity = 9.81;  // m/s^2

  // base with battery, shells, sensors and the four HAA drives: 27.66 kg [URDF]
  LinkData base = {27.6609,
                   {-0.01975, 0.00624, 0.00954},
                   {0.19618, 1.36922, 1.41640, 0.00193, 0.05199, -0.00312}};
  // hip: hip structure and the HFE drive [URDF]
  LinkData hip = {2.51203,
                  {0.05625, 0.01295, -0.00073},
                  {0.004924, 0.005918, 0.007496, -0.000125, -0.000018, -0.000026}};
  // thigh: thigh structure and the KFE drive [URDF]
  LinkData thigh = {3.27327,
                    {-0.00396, 0.02048, -0.22481},
                    {0.046201, 0.043373, 0.009416, 0.000862, 0.002889, 0.005806}};
  // shank with the foot [URDF]
  LinkData shank = {0.55505,
                    {0.05908, 0.00558, -0.07402},
                    {0.008378, 0.009683, 0.001503, 0.000051, 0.001678, -0.000015}};

  // joint offsets of the left front leg [URDF]
  std::array<double, 3> haa_offset = {0.2999, 0.104, 0.0};           // base origin -> HAA
  std::array<double, 3> hfe_offset = {0.0599, 0.08381, 0.0};         // HAA -> HFE
  std::array<double, 3> kfe_offset = {0.0, 0.1003, -0.285};          // HFE -> KFE
  std::array<double, 3> foot_offset = {0.08795, 0.01305, -0.33797};  // KFE -> foot frame
  // foot collision sphere: centre 0.0225 m above the foot frame along the
  // shank, radius 0.03 m [URDF]
  double foot_sphere_lift = 0.0225;  // m
  double foot_radius = 0.03;         // m
  // base collision box, centred on the base origin: 0.58 x 0.14 x 0.18 m [MJ]
  std::array<double, 3> base_half_size = {0.29, 0.07, 0.09};  // m

  // Joint limits of the left front leg (rad); mirrored for the others.
  // HAA [MJ]. HFE and KFE [here]: the sources give none (the URDF leaves them
  // free, [MJ] allows +-3 pi), but with no self-collision modelled the shank
  // must not fold through the thigh nor the knee flip over; the ranges lie
  // far outside what the default pose plus the action range reaches.
  std::array<double, 2> haa_limits = {-0.72, 0.49};
  std::array<double, 2> hfe_limits = {-2.0, 2.0};
  std::array<double, 2> kfe_limits = {-2.7, 0.5};
  // Default (standing) angles of the left front leg [OIGE]: HAA 0.03 outwards,
  // HFE 0.4, KFE -0.8; mirrored for the others (HFE -0.4, KFE 0.8 at the
  // hind legs).
  std::array<double, 3> default_angles = {0.03, 0.4, -0.8};

  // Drives. Effort and speed limits [URDF].
  double effort_limit = 80.0;    // N m
  double velocity_limit = 20.0;  // rad/s
  // PD gains [here], chosen by measurement (docs/quadruped.md): stiffer
  // than [LG] (80 / 2) so that a zero action holds the default pose under the
  // robot's weight (at 80 N m/rad the knees sag by 0.21 rad and the base
  // settles at 0.50 m, on the success threshold; here 0.05 rad and 0.533 m),
  // far softer than the paper's upstream drives (about 22,900 N m/rad,
  // limited to 1,000 N m, docs/upstream-implementations.md section 4.1).
  // The speed limit caps the torque at kd (velocity_limit - qdot) in the
  // direction of motion (sim/quadruped/quadruped_env.cc says why): with
  // kd = 6 that is 120 N m at rest, so the full 80 N m are available up to
  // 6.7 rad/s and none at 20 rad/s, the torque-speed line of a DC motor.
  double kp = 300.0;  // N m / rad
  double kd = 6.0;    // N m s / rad
  DriveMode drive_mode = DriveMode::kImplicitMotor;

  // Contacts [OIGE friction; here the rest]. With ODE's dContactApprox1 the
  // friction force is limited by mu times the normal force. The contact is a
  // spring-damper (ERP and CFM derived from it each step): stiff enough
  // that a standing robot sinks about a millimetre.
  double friction = 1.0;
  double contact_stiffness = 2.0e5;  // N / m
  double contact_damping = 4.0e3;    // N s / m
  // Speculative foot contacts (QuadrupedTaskConfig::speculative_contacts)
  // [here]: a foot above the ground gets a contact when the gap is at most
  // (its downward speed + this speed) times the physics step. The added
  // speed covers what the drives can add to a foot's speed within one step
  // (a knee reaches its 20 rad/s from rest within a step of 1/60 s), and
  // lies above the fastest landing measured on trained gaits (9.6 m/s,
  // docs/quadruped.md). A contact that is not needed applies no force, and
  // the extra rows were measured to cost no CPU time that shows, so the
  // bound is generous rather than tight.
  double speculative_speed = 10.0;  // m/s

  // Integration [here, by measurement in docs/quadruped.md]: ODE's
  // QuickStep iterations (0: the direct LCP solver dWorldStep). The physics
  // step is the task's (QuadrupedTaskConfig::physics_substeps).
  // QuickStep lets a standing robot's feet slide by centimetres; the direct
  // solver holds them to hundredths of a millimetre at twice the cost.
  int solver_iterations = 0;

  // Mirrors a left-front-leg vector to leg `leg`.
  static std::array<double, 3> Mirror(const std::array<double, 3>& v, int leg) {
    return {kLegSignX[leg] * v[0], kLegSignY[leg] * v[1], v[2]};
  }
  // Default angle of joint j, and its limits [lo, hi], mirrored to its leg.
  double DefaultAngle(int joint) const;
  std::array<double, 2> Limits(int joint) const;
  // Total mass of the robot (kg).
  double TotalMass() const { return base.mass + kNumLegs * (hip.mass + thigh.mass + shank.mass); }
};

// Sign of a joint's angle under the mirror of its leg: HAA turns about x and
// flips with the y mirror; HFE and KFE turn about y and flip with the x mirror.
inline double JointMirrorSign(int joint) {
  const int kind = joint / kNumLegs;
  const int leg = joint % kNumLegs;
  return kind == kHaa ? kLegSignY[leg] : kLegSignX[leg];
}

// Kinematics of one robot state. Angles in the joint order (12). Positions in
// the base frame.
struct LegPoints {
  std::array<double, 3> haa, hfe, kfe, foot_centre;  // m, base frame
};
LegPoints LegKinematics(const QuadrupedModel& model, int leg, const double* angles);
// Height of the base origin above flat ground when the robot stands level
// on all four feet with the given joint angles (m).
double StandingHeight(const QuadrupedModel& model, const double* angles);

// What the policy has to achieve.
enum class QuadrupedGoal {
  kTrackVelocity,  // walk at target_vel (velocity tracking)
  kRunForward,     // run along +x as fast as possible (running)
  kReachTarget,    // walk to target_pos and stay there (walking to target)
};

// How an action becomes joint position targets.
enum class ActionMode {
  kOffset,       // target = default + action_scale * a
  kIncremental,  // target += action_scale * a each step (upstream: 13.5 / 60), clamped to the
                 // limits
};

// Bounds ConfigFromSpec checks [env] values against.
inline constexpr double kMinControlHz = 1.0;     // a control step of at most a second
inline constexpr double kMaxControlHz = 1000.0;  // a control step of 1 ms
inline constexpr int kMaxPhysicsSubsteps = 64;   // as the manipulator's
// The longest physics step measured to stand and to swing a leg stably with
// the direct solver and the implicit drives (bench/quadruped_physics,
// docs/quadruped.md); longer ones were not measured.
inline constexpr double kMaxPhysicsStep = 1.0 / 60.0;  // s
inline constexpr double kMaxEpisodeSeconds = 3600.0;   // episodes are seconds long
inline constexpr double kMaxCoordinate = 1.0e4;        // m or m/s: finite, far beyond any task

// Settings of one quadruped task, from the task file's [env] section.
struct QuadrupedTaskConfig {
  QuadrupedGoal goal = QuadrupedGoal::kRunForward;
  double control_hz = 60.0;      // policy steps per simulated second
  double episode_seconds = 5.0;  // time-out (truncation) after this long
  // Physics steps per control step, each of control_dt / physics_substeps
  // (docs/quadruped.md measures the choice: with speculative contacts one
  // step of 1/60 s keeps a trained gait's feet within 3 mm of the surface,
  // closer than two steps of 1/120 s without them, at 1.8 times the speed).
  int physics_substeps = 1;
  // Foot contacts: false, a contact once the foot sphere is in the ground at
  // the start of a physics step (the foot sinks by up to a step's travel
  // before it acts: 3-4 cm at the 99th percentile of a trained gait at
  // 1/120 s, 6-8 cm at 1/60 s); true, also a speculative contact for a foot
  // that may reach the ground within the step, which lets it close the gap
  // and no more (QuadrupedEnv::AddContacts; docs/quadruped.md).
  bool speculative_contacts = true;
  // Base origin at reset; level, facing +x, joints at the default angles.
  std::array<double, 3> start_pos = {0.0, 0.0, 0.56};  // m
  double start_joint_velocity_noise = 0.1;             // rad/s, uniform in [-v, v]
  // Targets drawn uniformly per episode.
  Interval target_x = {0.0, 0.0};      // m (walking to target)
  Interval target_y = {0.0, 0.0};      // m
  Interval target_z = {0.0, 0.0};      // m
  Interval target_vel_x = {0.0, 0.0};  // m/s (velocity tracking)
  Interval target_vel_y = {0.0, 0.0};  // m/s
  Interval target_vel_z = {0.0, 0.0};  // m/s
  ActionMode action_mode = ActionMode::kOffset;
  double action_scale = 0.5;  // rad per unit action (per step when incremental)
  // The episode terminates when the base touches the ground (always) or its
  // origin leaves this box (m, world frame; infinite sides: no bound).
  std::array<double, 3> safe_box_min = {-kUnbounded, -kUnbounded, -kUnbounded};
  std::array<double, 3> safe_box_max = {kUnbounded, kUnbounded, kUnbounded};
  // Names of the observables the task declares, in declaration order; the
  // env fills exactly these (see ObservableDim).
  std::vector<std::string> observables;

  double control_dt() const { return 1.0 / control_hz; }
  double physics_dt() const { return control_dt() / physics_substeps; }
  int max_episode_steps() const {
    return static_cast<int>(std::lround(episode_seconds * control_hz));
  }
};

// The three tasks with the values of the shipped task files, each declaring
// every observable the task's prompt names.
QuadrupedTaskConfig VelocityTrackingConfig();
QuadrupedTaskConfig RunningConfig();
QuadrupedTaskConfig WalkingToTargetConfig();

// Dimension of a named observable the quadruped env can fill, or 0 if the
// name is unknown. Known: robot_pos (3), robot_rot (4, w x y z),
// robot_linvel (3), robot_angvel (3), actions (12), target_vel (3),
// target_pos (3).
int ObservableDim(std::string_view name);

// Reads a task's [env] section. Keys (all optional; defaults as above):
//   control_hz, episode_seconds, start_joint_velocity_noise   number
//   physics_substeps                                          whole number
//       from 1 to kMaxPhysicsSubsteps, giving a physics step of at most
//       kMaxPhysicsStep
//   start_pos                                                 [x, y, z]
//   target_x, target_y, target_z                              [lo, hi]
//   target_vx, target_vy, target_vz                           [lo, hi]
//   action_scale                                              number > 0
//   action_increments                                         number: 1 for
//       incremental targets (action_scale then per step), 0 for offsets
//   safe_box_min, safe_box_max                                [x, y, z] (m;
//       +-inf for no bound): leaving the box ends the episode
//   foot_contacts                                             "penetrating"
//       or "speculative" (QuadrupedTaskConfig::speculative_contacts)
// The goal follows from the task: a target velocity key (or an id ending in
// "velocity_tracking") makes a velocity-tracking task, a target position key
// (or "walking_to_target") a target-reaching one, anything else running.
// Problems (an unknown key, a wrong type or length, an unknown observable,
// a value outside the bounds above, a start below the standing height) are
// appended to *errors, if given.
QuadrupedTaskConfig ConfigFromSpec(const tasks::TaskSpec& spec,
                                   std::vector<std::string>* errors = nullptr,
                                   const QuadrupedModel& model = {});

}  // namespace rewardc::sim::quadruped
