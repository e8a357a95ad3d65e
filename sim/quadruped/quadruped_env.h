// A batch of independent quadrupeds on flat ground, one ODE world per env.
//
// Consumes: a QuadrupedModel (constants), a QuadrupedTaskConfig (the task)
// and per step the joint commands (num_envs x 12) in [-1, 1]. Produces: the
// VecEnv outputs (policy observation, named observables, termination flags).
//
// Per control step and env: the commands become joint position targets
// (default pose + action_scale * a, or increments of the last targets); then
// config.physics_substeps physics steps, each with the PD drives (explicit torques or
// ODE motor rows, QuadrupedModel::drive_mode), the contacts of the four foot
// spheres and the base box with the ground (friction proportional to the
// normal force), and one ODE step. The episode terminates when the base
// touches the ground, leaves the task's safe box (the base origin) or the
// simulation diverges (see kDivergedSpeed), and is truncated at
// max_episode_steps.
//
// Policy observation (float, 48), in order, after the upstream ANYmal task
// (docs/upstream-implementations.md section 4.1):
//   [0, 3)    base linear velocity in the base frame * kLinVelObsScale
//   [3, 6)    base angular velocity in the base frame * kAngVelObsScale
//   [6, 9)    gravity direction in the base frame (unit vector)
//   [9, 12)   the task's command, in the heading frame (the base frame turned
//             about z only):
//               velocity tracking  target velocity x, y * kLinVelObsScale,
//                                  then base y * kLateralObsScale
//               running            the direction of world +x (x, y), then
//                                  base y * kLateralObsScale
//               walking to target  target - base (x, y) in m, then the
//                                  distance in the ground plane
//   [12, 24)  joint angles - default angles (rad)
//   [24, 36)  joint velocities * kJointVelObsScale
//   [36, 48)  the last actions
// The trainer's running normalisation sees these; the scales keep every
// entry near order one before it does.
//
// Named observables (world frame): robot_pos (base origin), robot_rot
// (w, x, y, z), robot_linvel (velocity of the base origin), robot_angvel,
// actions (the clamped actions of the last step), target_vel, target_pos.
#pragma once

#include <ode/ode.h>

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sim/batch_env.h"
#include "sim/ode.h"
#include "sim/quadruped/quadruped.h"

namespace rewardc::sim::quadruped {

inline constexpr int kObsDim = 48;
inline constexpr double kLinVelObsScale = 2.0;     // upstream
inline constexpr double kAngVelObsScale = 0.25;    // upstream
inline constexpr double kJointVelObsScale = 0.05;  // upstream
inline constexpr double kLateralObsScale = 0.5;    // |y| <= 2 m is the goal

// Speeds no body of a sound simulation reaches (a foot at 20 rad/s on a
// 0.6 m leg moves at 12 m/s): beyond them the integration has blown up and
// the env stops stepping that robot before ODE does something worse.
inline constexpr double kDivergedSpeed = 100.0;         // m/s
inline constexpr double kDivergedAngularSpeed = 500.0;  // rad/s

// The drive law, on one ODE hinge joint (its angle q and rate qd read by
// the caller). Explicit: returns the torque kp (q* - q) - kd qd, limited to
// +-tau_max and to no push beyond the speed limit, and adds it to the joint.
// Implicit: sets the joint's motor row so that ODE applies
// kp (q* - q) - kd qd_next within +-tau_max (see the .cc for why), and
// returns the torque that law gives at the current rate.
double ApplyExplicitPd(dJointID joint, double target, double q, double qd, double kp, double kd,
                       double tau_max, double v_max);
double ApplyImplicitPd(dJointID joint, double target, double q, double qd, double kp, double kd,
                       double tau_max, double v_max);

struct QuadrupedEnvOptions {
  int num_envs = 1;     // batch size
  int num_threads = 1;  // threads stepping the batch (the caller counts as one)
};

class QuadrupedEnv final : public BatchEnv {
 public:
  // The config's observables must all be known (see ObservableDim);
  // ConfigFromSpec drops unknown ones and reports them.
  QuadrupedEnv(const QuadrupedModel& model, const QuadrupedTaskConfig& config,
               const QuadrupedEnvOptions& options);
  ~QuadrupedEnv() override;

  // Steps every env (BatchEnv::Step), limp if SetLimpForNextStep asked so.
  void Step(std::span<const float> actions) override;
  // scripted:stand, scripted:zero (sim/quadruped/quadruped_controllers.h)
  std::vector<std::string> ScriptedPolicyNames() const override;
  bool ScriptedActions(std::string_view name, std::span<float> actions) const override;

  // Switches the drives of every env off (limp joints) or on for the next
  // Step only; the zero controller sets it, every Step clears it.
  void SetLimpForNextStep(bool limp) const { limp_next_step_ = limp; }

  const QuadrupedModel& model() const { return model_; }
  const QuadrupedTaskConfig& config() const { return config_; }
  int substeps() const { return config_.physics_substeps; }
  double physics_dt() const { return config_.physics_dt(); }

  // State after the last Step / reset, row-major per env, world frame.
  std::span<const double> pos() const { return pos_; }                    // (n x 3) base origin, m
  std::span<const double> quat() const { return quat_; }                  // (n x 4) w, x, y, z
  std::span<const double> rot() const { return rot_; }                    // (n x 9) row-major R
  std::span<const double> linvel() const { return linvel_; }              // (n x 3) m/s
  std::span<const double> angvel() const { return angvel_; }              // (n x 3) rad/s
  std::span<const double> joint_pos() const { return joint_pos_; }        // (n x 12) rad
  std::span<const double> joint_vel() const { return joint_vel_; }        // (n x 12) rad/s
  std::span<const double> joint_target() const { return joint_target_; }  // (n x 12) rad
  // (n x 12) N m, the drive torques of the last physics step
  std::span<const double> joint_torque() const { return joint_torque_; }
  std::span<const double> foot_pos() const { return foot_pos_; }      // (n x 4 x 3) sphere centres
  std::span<const double> target_pos() const { return target_pos_; }  // (n x 3) m
  std::span<const double> target_vel() const { return target_vel_; }  // (n x 3) m/s
  std::span<const double> last_action() const { return last_action_; }  // (n x 12) in [-1, 1]
  // (n) deepest penetration of a foot into the ground over the last
  // control step's physics steps (m, 0 without contact)
  std::span<const double> max_penetration() const { return max_penetration_; }
  // (n) 1 where the base touched the ground in the last control step
  std::span<const uint8_t> base_contact() const { return base_contact_; }

  // Kinetic plus potential energy of env i's robot (J), the ground at z = 0.
  double MechanicalEnergy(int i) const;
  // Largest distance between the two bodies' anchor points of any joint of
  // env i (m): how far the solver lets the joints come apart.
  double JointSeparation(int i) const;
  // Places env i's robot: base origin, orientation (w, x, y, z), base
  // velocities (world frame), joint angles and velocities (12 each). For
  // tests and measurements; the targets become the given angles.
  void SetState(int i, const std::array<double, 3>& pos, const std::array<double, 4>& quat,
                const std::array<double, 3>& linvel, const std::array<double, 3>& angvel,
                std::span<const double> joint_pos, std::span<const double> joint_vel);

 private:
  // One robot's ODE objects.
  struct Robot {
    std::unique_ptr<OdeWorld> world;
    std::array<dBodyID, kNumBodies> bodies{};   // base, then hip, thigh, shank per leg
    std::array<dJointID, kNumJoints> joints{};  // in the joint order
    dJointGroupID contacts = nullptr;
  };

  // BatchEnv
  void ResetEnv(int i) override;
  bool StepEnv(int i, const float* action) override;

  void Build(Robot& robot);
  void ApplyDrives(int i, bool limp);
  void AddContacts(int i, double h);
  void ReadState(int i);     // ODE -> pos_, quat_, ..., joint_pos_, foot_pos_
  bool Failed(int i) const;  // base on the ground, out of the box, or diverged
  void WriteOutputs(int i);  // policy observation and observables of env i
  bool BaseTouchesGround(int i) const;
  // Some body moves faster than kDivergedSpeed / kDivergedAngularSpeed (or
  // not at a finite speed): the integration has blown up.
  static bool Diverged(const Robot& robot);

  const QuadrupedModel model_;
  const QuadrupedTaskConfig config_;
  std::array<double, kNumJoints> default_angles_{};
  std::array<std::array<double, 2>, kNumJoints> limits_{};

  // Component offset in the layout of each known observable, -1 when not declared.
  int off_pos_ = -1, off_rot_ = -1, off_linvel_ = -1, off_angvel_ = -1;
  int off_actions_ = -1, off_target_vel_ = -1, off_target_pos_ = -1;

  std::vector<Robot> robots_;  // (n)
  mutable bool limp_next_step_ = false;
  bool limp_this_step_ = false;  // read by StepEnv: the flag as Step found it

  std::vector<double> pos_;              // (n x 3)
  std::vector<double> quat_;             // (n x 4)
  std::vector<double> rot_;              // (n x 9)
  std::vector<double> linvel_;           // (n x 3)
  std::vector<double> angvel_;           // (n x 3)
  std::vector<double> joint_pos_;        // (n x 12)
  std::vector<double> joint_vel_;        // (n x 12)
  std::vector<double> joint_target_;     // (n x 12)
  std::vector<double> joint_torque_;     // (n x 12)
  std::vector<double> foot_pos_;         // (n x 12)
  std::vector<double> target_pos_;       // (n x 3)
  std::vector<double> target_vel_;       // (n x 3)
  std::vector<double> last_action_;      // (n x 12)
  std::vector<double> max_penetration_;  // (n)
  std::vector<uint8_t> base_contact_;    // (n) the base touched the ground in the last step
  std::vector<uint8_t> diverged_;        // (n) the simulation blew up; the episode ends
};

// Builds an env for a loaded task spec. Returns nullptr and fills *errors if
// the spec's [env] section or observables do not fit the quadruped.
std::unique_ptr<QuadrupedEnv> MakeQuadrupedEnv(const tasks::TaskSpec& spec,
                                               const QuadrupedEnvOptions& options,
                                               std::vector<std::string>* errors,
                                               const QuadrupedModel& model = {});

}  // namespace rewardc::sim::quadruped
