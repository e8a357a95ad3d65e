// A batch of independent quadcopters, one ODE world per env.
//
// Consumes: a QuadcopterModel (constants), a QuadcopterTaskConfig (the task)
// and per step the rotor commands (num_envs x 4) in [-1, 1]. Produces: the
// VecEnv outputs (policy observation, named observables, termination flags).
//
// Per control step and env: the commands map to thrust fractions (a + 1) / 2;
// the normalised rotor speeds follow sqrt(command) through a first-order lag;
// each rotor pushes along body +z (or, with the model's thrust_frame
// kTransposedR, along upstream's R^T e_z at the rotor) with max_rotor_thrust *
// speed^2 (plus a small per-env noise) and twists the body about z with
// yaw_torque_per_thrust times that thrust (zero by default, as upstream). Gravity, linear drag
// (zero by default), rotational drag and, inside the wind region, the wind force act on the body.
// The episode terminates when the copter leaves the safe box or turns upside down, and is truncated
// at max_episode_steps.
//
// Policy observation (float), in order, world frame:
//   [0, 3)    kReachTarget: target_pos - pos (m);  kTrackVelocity: target_vel - vel (m/s)
//   [3, 12)   rotation matrix columns: body x, y, z axes
//   [12, 15)  linear velocity (m/s)
//   [15, 18)  angular velocity * kAngVelObsScale
//   [18]      kTrackVelocity only: target height - z (m)
// With absolute_target_obs the differences give way to both of their terms:
//   [0, 3)    target_pos (m), or target_vel (m/s)
//   [18, 21)  kReachTarget: pos (m);  [18, 20) kTrackVelocity: target height, z (m)
#pragma once

#include <ode/ode.h>

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sim/batch_env.h"
#include "sim/ode.h"
#include "sim/quadcopter/quadcopter.h"

namespace rewardc::sim {

// Angular rates reach about 10 rad/s in aggressive flight; this brings them
// to order one in the policy observation.
inline constexpr double kAngVelObsScale = 0.1;

struct QuadcopterEnvOptions {
  int num_envs = 1;     // batch size
  int num_threads = 1;  // threads stepping the batch (the caller counts as one)
};

class QuadcopterEnv final : public BatchEnv {
 public:
  // The config's observables must all be known (see QuadcopterObservableDim);
  // ConfigFromSpec drops unknown ones and reports them.
  QuadcopterEnv(const QuadcopterModel& model, const QuadcopterTaskConfig& config,
                const QuadcopterEnvOptions& options);
  ~QuadcopterEnv() override;

  // scripted:hover, scripted:zero (sim/quadcopter/quadcopter_controllers.h)
  std::vector<std::string> ScriptedPolicyNames() const override;
  bool ScriptedActions(std::string_view name, std::span<float> actions) const override;

  const QuadcopterModel& model() const { return model_; }
  const QuadcopterTaskConfig& config() const { return config_; }

  // State after the last Step / reset, row-major per env, world frame.
  std::span<const double> pos() const { return pos_; }                  // (n x 3) m
  std::span<const double> quat() const { return quat_; }                // (n x 4) w, x, y, z
  std::span<const double> rot() const { return rot_; }                  // (n x 9) row-major R
  std::span<const double> linvel() const { return linvel_; }            // (n x 3) m/s
  std::span<const double> angvel() const { return angvel_; }            // (n x 3) rad/s
  std::span<const double> target_pos() const { return target_pos_; }    // (n x 3) m
  std::span<const double> target_vel() const { return target_vel_; }    // (n x 3) m/s
  std::span<const double> rotor_speed() const { return rotor_speed_; }  // (n x 4) in [0, 1]
  // (n x 4) in [-1, 1], or the raw policy output with raw_actions_observable
  std::span<const double> last_action() const { return last_action_; }

 private:
  // BatchEnv
  void ResetEnv(int i) override;
  bool StepEnv(int i, const float* action) override;

  void ReadBodyState(int i);  // ODE body -> pos_, quat_, rot_, linvel_, angvel_
  bool Failed(int i) const;   // out of the safe box, or flipped
  void WriteOutputs(int i);   // policy observation and observables of env i

  const QuadcopterModel model_;
  const QuadcopterTaskConfig config_;

  // Component offset in the layout of each known observable, -1 when not declared.
  int off_copter_pos_ = -1, off_copter_rot_ = -1, off_target_pos_ = -1, off_angvels_ = -1;
  int off_actions_ = -1, off_linvels_ = -1, off_target_vel_ = -1;
  // Per-substep gain of the motor lag: 1 - exp(-h / motor_time_constant).
  double motor_gain_ = 0.0;

  std::vector<std::unique_ptr<OdeWorld>> worlds_;  // (n) one world per env
  std::vector<dBodyID> bodies_;                    // (n) the copter of each world

  std::vector<double> pos_;          // (n x 3)
  std::vector<double> quat_;         // (n x 4)
  std::vector<double> rot_;          // (n x 9)
  std::vector<double> linvel_;       // (n x 3)
  std::vector<double> angvel_;       // (n x 3)
  std::vector<double> target_pos_;   // (n x 3)
  std::vector<double> target_vel_;   // (n x 3)
  std::vector<double> rotor_speed_;  // (n x 4) normalised rotor speed, lagged
  std::vector<double> last_action_;  // (n x 4) the last step's actions, as last_action()
};

// Builds an env for a loaded task spec: ConfigFromSpec, and the model with
// the spec's constants (ModelFromSpec) over `model`. Returns nullptr and
// fills *errors if the spec's [env] section or observables do not fit the
// quadcopter.
std::unique_ptr<QuadcopterEnv> MakeQuadcopterEnv(const tasks::TaskSpec& spec,
                                                 const QuadcopterEnvOptions& options,
                                                 std::vector<std::string>* errors,
                                                 const QuadcopterModel& model = {});

}  // namespace rewardc::sim
