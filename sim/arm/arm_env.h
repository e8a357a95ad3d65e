// A batch of independent arm-and-ball envs, one ODE world per env.
//
// Consumes: an ArmModel (constants), an ArmTaskConfig (the task) and per
// step the actions (num_envs x 7) in [-1, 1]. Produces: the VecEnv outputs
// (policy observation, named observables and evaluation-only signals,
// termination flags).
//
// Per control step and env: each joint's drive target moves by
// action_scale * dt * a (clamped to the joint limits), as upstream. Then, per
// physics substep, every joint follows its target through its drive
// (StepJointDrive: stiff PD within the torque and speed limits), the tool is
// moved along the new forward kinematics as a kinematic body (pose at the
// start of the substep, velocity carrying it to the end), the ball's contacts
// with the tool, the table and the ground are found, and the world steps
// with ODE's exact solver (dWorldStep).
//
// Blocking. The links are not ODE bodies, so nothing pushes them out of the
// table or the ground; instead the arm is not moved into them. After the
// drives' substep, the arm's probes (sim/arm/arm_scenes.h) are tested at the
// new pose; if any penetrates a static geom by more than kArmSlop (or, on
// the table, the tool presses a resting ball into its support), the joints
// are advanced one at a time from the old pose, each as far as it can go
// without penetrating deeper than the old pose did (a bisection on its
// step), and a held joint's speed becomes what it moved. The arm so stops at
// the surface, as a stiff arm against a rigid table does, and keeps moving
// along it with the joints that do not drive it in; its drive targets keep
// integrating the actions (upstream's drives also push on against a table).
// This is done in every scene: the gripper stops at the table and the
// ground, the basket and the tray at the ground.
// The episode terminates when the ball's centre drops below
// terminate_ball_z_below or leaves the tool by more than
// terminate_ball_tool_distance_above, or, with terminate_arm_touching_ground,
// when the arm touches the ground in any physics substep
// (SceneGeoms::TouchesGround): in catching a basket set down on the ground
// keeps the ball above upstream's z < 0.02, and a policy learned to catch the
// ball and put it down there (docs/fidelity-arm.md, "Blocking"). The episode
// is truncated at max_episode_steps.
//
// Policy observation (float), clipped to [-5, 5] as upstream:
//   basket, plate (23):  joint positions scaled to [-1, 1] by their limits (7),
//                        joint velocities * 0.1 (7), ball position (3),
//                        tool - ball (3), ball velocity (3)
//   table (29):          scaled joint positions (7), joint velocities * 0.01 (7),
//                        ball velocity (3), ball angular velocity (3),
//                        hole - ball (3), ball position (3), gripper - ball (3)
// The upstream pushing observation has no gripper - ball vector (the policy
// must infer the gripper from the joints); it is added here because the
// training budget is minutes, not hours (docs/fidelity-arm.md).
#pragma once

#include <ode/ode.h>

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sim/arm/arm.h"
#include "sim/arm/arm_scenes.h"
#include "sim/batch_env.h"
#include "sim/ode.h"

namespace rewardc::sim::arm {

inline constexpr double kObsClip = 5.0;  // upstream clipObservations

// Contact between the ball and everything it touches [EST]: soft enough to
// stay stable for a 1 g ball, stiff enough that a resting ball sinks less
// than 0.1 mm (checked by the tests).
inline constexpr double kContactErp = 0.5;
inline constexpr double kContactCfm = 1e-5;
inline constexpr double kBounceThreshold = 0.2;  // m/s, below it no bounce (upstream PhysX)
// ODE's penetration recovery: at most this speed (a ball resting in the
// basket sinks by at most the surface layer) [EST].
inline constexpr double kMaxCorrectingVel = 0.1;  // m/s
inline constexpr double kSurfaceLayer = 0.0005;   // m
// The world steps with ODE's exact solver (dWorldStep), not the iterative
// one (QuickStep), which reorders its constraints with a process-wide random
// generator and so made results depend on the thread count. When the gripper
// squeezes the ball against the table (a contact set with no solution) the
// exact solver reports an "LCP internal error" and recovers; sim/ode.h counts
// those messages (docs/fidelity-arm.md, "Contacts").

// How deep the arm's probes may enter the table or the ground before a
// step is blocked, and how finely a blocked joint's step is cut [EST: the
// TCP moves at most about 2 cm per 120 Hz step, so 4 halvings stop the arm
// within about 1.3 mm of the surface, and the next steps close the gap; the
// slop keeps an arm resting on the surface from being blocked by round-off.
// 6 halvings cost a third more per blocked step in sim_bench for nothing a
// policy would notice].
inline constexpr double kArmSlop = 0.001;  // m
inline constexpr int kBlockBisections = 4;

struct ArmEnvOptions {
  int num_envs = 1;     // batch size
  int num_threads = 1;  // threads stepping the batch (the caller counts as one)
};

class ArmEnv final : public BatchEnv {
 public:
  // The config's observables must all be known (see ArmObservableDim);
  // ConfigFromSpec drops unknown ones and reports them.
  ArmEnv(const ArmModel& model, const ArmTaskConfig& config, const ArmEnvOptions& options);
  ~ArmEnv() override;

  // scripted:hold, scripted:zero, and for the table scene scripted:push
  // (sim/arm/arm_controllers.h)
  std::vector<std::string> ScriptedPolicyNames() const override;
  bool ScriptedActions(std::string_view name, std::span<float> actions) const override;

  // Puts env i's ball at pos (3, m) with velocity vel (3, m/s), not
  // spinning, and refreshes its outputs: for tests and demonstrations.
  void SetBallState(int i, const double pos[3], const double vel[3]);

  const ArmModel& model() const { return model_; }
  const ArmTaskConfig& config() const { return config_; }
  const Frame& tool_mount() const { return mount_; }

  // State after the last Step / reset, row-major per env, world frame.
  std::span<const double> q() const { return q_; }              // (n x 7) rad
  std::span<const double> qd() const { return qd_; }            // (n x 7) rad/s
  std::span<const double> target() const { return target_; }    // (n x 7) rad, drive targets
  std::span<const double> start_q() const { return start_q_; }  // (n x 7) rad, this episode's start
  std::span<const double> last_action() const { return last_action_; }  // (n x 7) in [-1, 1]
  std::span<const double> ball_pos() const { return ball_pos_; }        // (n x 3) m
  std::span<const double> ball_vel() const { return ball_vel_; }        // (n x 3) m/s
  std::span<const double> ball_angvel() const { return ball_angvel_; }  // (n x 3) rad/s
  // The arm's frames of env i (joints and TCP), and the tool's frame.
  const ArmPose& pose(int i) const { return poses_[i]; }
  const Frame& tool_frame(int i) const { return tool_frames_[i]; }
  // Joint substeps env i's blocking held back since construction (see
  // "Blocking" above), for tests and diagnostics.
  long blocked_joint_steps(int i) const { return blocked_joint_steps_[i]; }

 private:
  struct World;  // one env's ODE objects

  // BatchEnv
  void ResetEnv(int i) override;
  bool StepEnv(int i, const float* action) override;

  void PlaceTool(int i, const Frame& from, const Frame& to, double h);
  void AddContacts(int i);
  // The ball, if the tool must not press it into what it rests on (the
  // table scene), else nullptr.
  dGeomID PinchBall(int i) const;
  // The deepest penetration of env i's arm at joint angles q (poses_[i] is
  // left at q).
  double Depth(int i, const JointVector& q, dGeomID ball);
  // Moves env i's joints (q_, qd_) from `before` towards `after` as far as
  // blocking allows; returns the tool frame there (poses_[i] is set).
  Frame Block(int i, const JointVector& before, const JointVector& after, double h);
  void ReadBallState(int i);
  bool Failed(int i) const;  // the ball dropped or left the tool, or the arm touched the ground
  void WriteOutputs(int i);

  const ArmModel model_;
  const ArmTaskConfig config_;
  const Frame mount_;  // the tool's frame in the TCP frame

  // Component offset in the layout of each known observable, -1 when not declared.
  int off_ball_pos_ = -1, off_ball_vel_ = -1, off_ball_angvel_ = -1, off_tool_pos_ = -1;
  int off_tool_rot_ = -1, off_gripper_pos_ = -1, off_hole_pos_ = -1, off_joint_pos_ = -1;
  int off_joint_vel_ = -1, off_actions_ = -1, off_ball_start_pos_ = -1;

  std::vector<std::unique_ptr<World>> worlds_;  // (n)

  std::vector<double> q_, qd_, target_, start_q_, last_action_;  // (n x 7) each
  std::vector<double> ball_pos_, ball_vel_, ball_angvel_;        // (n x 3) each
  std::vector<double> ball_start_pos_;     // (n x 3) where ResetEnv placed the ball
  std::vector<ArmPose> poses_;             // (n)
  std::vector<Frame> tool_frames_;         // (n)
  std::vector<long> blocked_joint_steps_;  // (n)
  std::vector<uint8_t> touched_ground_;    // (n) in this control step (when it terminates)
};

// Builds an env for a loaded task spec. Returns nullptr and fills *errors if
// the spec's [env] section or observables do not fit the manipulator.
std::unique_ptr<ArmEnv> MakeArmEnv(const tasks::TaskSpec& spec, const ArmEnvOptions& options,
                                   std::vector<std::string>* errors, const ArmModel& model = {});

}  // namespace rewardc::sim::arm
