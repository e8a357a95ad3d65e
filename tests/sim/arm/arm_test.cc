// Behaviour of the arm model, its scenes, the batched env and the scripted
// controllers.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "base/rng.h"
#include "sim/arm/arm.h"
#include "sim/arm/arm_controllers.h"
#include "sim/arm/arm_env.h"
#include "sim/arm/arm_scenes.h"
#include "sim/task_env.h"
#include "tasks/task_spec.h"

namespace rewardc::sim::arm {
namespace {

tasks::TaskSpec LoadOrDie(const std::string& id) {
  tasks::LoadResult loaded = tasks::LoadTask(id);
  if (!loaded.spec) {
    ADD_FAILURE() << id << ": " << (loaded.errors.empty() ? "" : loaded.errors[0].message);
    return {};
  }
  return *loaded.spec;
}

ArmTaskConfig ShippedConfig(const std::string& id) {
  std::vector<std::string> errors;
  ArmTaskConfig config = ConfigFromSpec(LoadOrDie(id), &errors);
  EXPECT_TRUE(errors.empty()) << id << ": " << (errors.empty() ? "" : errors[0]);
  return config;
}

double Distance(const double* a, const double* b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

// Runs a scripted policy for the whole episode; returns the steps taken.
[[maybe_unused]] int RunScripted(ArmEnv& env, const std::string& name, int env_index,
                                 const std::function<void(int step)>& each_step = {}) {
  std::vector<float> actions(env.num_envs() * kArmActDim, 0.0f);
  int steps = 0;
  while (true) {
    EXPECT_TRUE(env.ScriptedActions(name, actions));
    env.Step(actions);
    ++steps;
    if (each_step) each_step(steps);
    if (env.terminated()[env_index] || env.truncated()[env_index]) return steps;
  }
}

// A batch of the shipped task's env.
std::unique_ptr<ArmEnv> ShippedEnv(const std::string& id, int n, int threads = 1,
                                   ArmTaskConfig* out_config = nullptr) {
  ArmTaskConfig config = ShippedConfig(id);
  if (out_config != nullptr) *out_config = config;
  return std::make_unique<ArmEnv>(ArmModel{}, config, ArmEnvOptions{n, threads});
}

// --- model -----------------------------------------------------------------

TEST(ArmModelTest, StartPoseHoldsTheToolInFrontOfTheBase) {
  // TCP of the upstream catching / balancing pose, from an independent
  // evaluation of the Panda's modified-DH chain: the hand points forward
  // (+x), fingers opening along y.
  ArmModel model;
  ArmPose pose;
  ForwardKinematics(model, {0, 0, 0}, {0.0, -0.872, 0.0, -2.0, 0.0, 2.618, 0.785}, &pose);
  EXPECT_NEAR(pose.tcp.p[0], 0.3396, 1e-3);
  EXPECT_NEAR(pose.tcp.p[1], 0.0, 1e-3);
  EXPECT_NEAR(pose.tcp.p[2], 0.9093, 1e-3);
  EXPECT_NEAR(pose.tcp.Axis(2)[0], 0.997, 1e-3);  // TCP z along +x
  EXPECT_NEAR(std::abs(pose.tcp.Axis(1)[1]), 1.0, 1e-3);
  // the zero pose stands straight up: flange at 0.333 + 0.316 + 0.384 - 0.107 below...
  ForwardKinematics(model, {0, 0, 0}, {0, 0, 0, 0, 0, 0, 0}, &pose);
  EXPECT_NEAR(pose.tcp.p[0], 0.088, 1e-9);
  EXPECT_NEAR(pose.tcp.p[2], 0.333 + 0.316 + 0.384 - 0.107 - 0.1034, 1e-9);
}

TEST(ArmModelTest, JacobianMatchesFiniteDifferences) {
  ArmModel model;
  const JointVector q = {0.3, -0.5, 0.2, -1.8, 0.4, 1.9, -0.3};
  ArmPose pose;
  ForwardKinematics(model, {0, 0, 0}, q, &pose);
  std::array<double, 6 * kArmJoints> jac;
  TcpJacobian(pose, &jac);
  const double eps = 1e-6;
  for (int j = 0; j < kArmJoints; ++j) {
    JointVector qp = q;
    qp[j] += eps;
    ArmPose moved;
    ForwardKinematics(model, {0, 0, 0}, qp, &moved);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR((moved.tcp.p[k] - pose.tcp.p[k]) / eps, jac[k * kArmJoints + j], 1e-5);
    }
  }
}

TEST(ArmModelTest, DriveFollowsAStepWithTheStiffDrivesTimeConstant) {
  // kp = 400, kd = 80: an overdamped drive whose slow pole is near kp / kd
  // = 5 / s, so a small step is 63 % done after about 0.2 s.
  ArmModel model;
  double q = 0.0, qd = 0.0;
  const double h = 1.0 / 240.0;
  int steps = 0;
  while (q < 0.632 * 0.1 && steps < 1000) {
    StepJointDrive(model, 0, 0.1, h, &q, &qd);
    ++steps;
  }
  EXPECT_NEAR(steps * h, 0.2, 0.03);
}

// TCP positions (n x 3 per step) over 2 s of random full actions, with every
// drive inertia scaled, and the torque limits lifted or not.
std::vector<double> RandomTcpTrace(double inertia_scale, bool torque_limits) {
  ArmModel model;
  for (double& i : model.drive_inertia) i *= inertia_scale;
  if (!torque_limits) model.tau_max.fill(1e9);
  ArmEnv env(model, CatchingConfig(), {.num_envs = 4});
  env.Reset(8);
  base::Rng rng(5);
  std::vector<float> actions(4 * kArmActDim);
  std::vector<double> tcp;
  for (int s = 0; s < 120; ++s) {
    if (s % 10 == 0) {
      for (float& a : actions) a = static_cast<float>(rng.Uniform(-1.0, 1.0));
    }
    env.Step(actions);
    for (int i = 0; i < 4; ++i) {
      tcp.insert(tcp.end(), env.pose(i).tcp.p.begin(), env.pose(i).tcp.p.end());
    }
  }
  return tcp;
}

double WorstDistance(const std::vector<double>& a, const std::vector<double>& b) {
  double worst = 0.0;
  for (size_t k = 0; k < a.size(); k += 3) worst = std::max(worst, Distance(&a[k], &b[k]));
  return worst;
}

TEST(ArmModelTest, TheDriveLawBarelyDependsOnTheEstimatedInertias) {
  // The drive inertias are estimates. With kd = 80 the drives are
  // overdamped (near critical at joint 2), so without torque limits their
  // motion is set mostly by kp / kd: halving or doubling every inertia moves
  // the TCP by centimetres (3 and 6 measured), not decimetres, over 2 s of
  // random full actions. With the limits, heavier links saturate the torque
  // sooner and lag more (18 cm for double inertias); these figures are
  // recorded as test properties and discussed in docs/fidelity-arm.md.
  const std::vector<double> nominal = RandomTcpTrace(1.0, false);
  const std::vector<double> nominal_limited = RandomTcpTrace(1.0, true);
  for (double scale : {0.5, 2.0}) {
    const double free = WorstDistance(nominal, RandomTcpTrace(scale, false));
    const double limited = WorstDistance(nominal_limited, RandomTcpTrace(scale, true));
    const std::string tag = scale < 1.0 ? "x0.5" : "x2";
    RecordProperty("tcp_deviation_no_torque_limit_" + tag + "_m", std::to_string(free));
    RecordProperty("tcp_deviation_torque_limited_" + tag + "_m", std::to_string(limited));
    EXPECT_LT(free, 0.1) << "inertias x" << scale;
  }
}

// --- limits ------------------------------------------------------------------

TEST(ArmEnvTest, JointPositionAndSpeedLimitsHoldUnderRandomFullActions) {
  for (const char* id : {"manipulator/ball_catching", "manipulator/ball_pushing"}) {
    auto env = ShippedEnv(id, 8);
    env->Reset(5);
    const ArmModel& m = env->model();
    base::Rng rng(11);
    std::vector<float> actions(8 * kArmActDim);
    double max_speed_ratio = 0.0;
    for (int s = 0; s < 400; ++s) {
      // bang-bang actions held for 30 steps drive every joint into its stops
      if (s % 30 == 0) {
        for (float& a : actions) a = rng.Uniform() < 0.5 ? -1.0f : 1.0f;
      }
      env->Step(actions);
      for (int i = 0; i < 8; ++i) {
        for (int j = 0; j < kArmJoints; ++j) {
          const double q = env->q()[i * kArmJoints + j];
          const double qd = env->qd()[i * kArmJoints + j];
          const double t = env->target()[i * kArmJoints + j];
          ASSERT_GE(q, m.q_min[j]) << id << " joint " << j;
          ASSERT_LE(q, m.q_max[j]) << id << " joint " << j;
          ASSERT_GE(t, m.q_min[j]);
          ASSERT_LE(t, m.q_max[j]);
          ASSERT_LE(std::abs(qd), m.qd_max[j] + 1e-12) << id << " joint " << j;
          max_speed_ratio = std::max(max_speed_ratio, std::abs(qd) / m.qd_max[j]);
        }
      }
      env->ResetDone();
    }
    EXPECT_GT(max_speed_ratio, 0.999) << "the speed limit is reached, not merely respected";
  }
}

TEST(ArmEnvTest, ATargetStepMovesTheJointNoFasterThanItsTorqueLimitAllows) {
  // a wrist joint (12 N m over 0.05 kg m^2: 240 rad/s^2) from rest
  ArmModel model;
  double q = 0.0, qd = 0.0;
  const double h = 1.0 / 240.0;
  StepJointDrive(model, 4, 1.0, h, &q, &qd);
  EXPECT_NEAR(qd, h * model.tau_max[4] / model.drive_inertia[4], 1e-12);
}

// --- scenes and scripted policies ---------------------------------------------

TEST(ArmEnvTest, HoldKeepsABallDroppedOnTheTrayCentreOnTheTray) {
  ArmTaskConfig config = ShippedConfig("manipulator/ball_balancing");
  config.ball_start_x = {0.35, 0.35};  // the tray's centre
  config.ball_start_y = {0.0, 0.0};
  ArmEnv env(ArmModel{}, config, {.num_envs = 2});
  env.Reset(3);
  const double start[3] = {env.tool_frame(0).p[0], env.tool_frame(0).p[1], env.tool_frame(0).p[2]};
  double worst = 0.0;
  const int steps = RunScripted(env, "scripted:hold", 0, [&](int step) {
    if (step > 60)
      worst = std::max(worst, Distance(&env.ball_pos()[0], env.tool_frame(0).p.data()));
  });
  EXPECT_EQ(steps, env.max_episode_steps());
  EXPECT_TRUE(env.truncated()[0]) << "the episode ran to its time-out";
  // resting on the top surface: the ball's centre one radius above the tray centre
  EXPECT_NEAR(worst, config.ball_radius, 2e-3);
  EXPECT_LT(Distance(env.tool_frame(0).p.data(), start), 1e-9) << "the tray did not move";
}

TEST(ArmEnvTest, ZeroAndHoldKeepTheStartPose) {
  auto env = ShippedEnv("manipulator/ball_pushing", 4);
  env->Reset(9);
  std::vector<double> start(env->q().begin(), env->q().end());
  for (const char* name : {"scripted:zero", "scripted:hold"}) {
    std::vector<float> actions(4 * kArmActDim);
    for (int s = 0; s < 50; ++s) {
      ASSERT_TRUE(env->ScriptedActions(name, actions));
      env->Step(actions);
    }
    for (size_t k = 0; k < start.size(); ++k) EXPECT_NEAR(env->q()[k], start[k], 1e-9) << name;
  }
}

TEST(ArmEnvTest, TheBasketHoldsABallDroppedIntoIt) {
  ArmTaskConfig config;
  auto env = ShippedEnv("manipulator/ball_catching", 1, 1, &config);
  env->Reset(1);
  const std::array<double, 3> c = env->tool_frame(0).p;
  const double pos[3] = {c[0] + 0.01, c[1] - 0.01, c[2] + 0.3};
  const double vel[3] = {0.0, 0.0, 0.0};
  env->SetBallState(0, pos, vel);
  const int steps = RunScripted(*env, "scripted:hold", 0);
  EXPECT_EQ(steps, env->max_episode_steps());
  const double* b = &env->ball_pos()[0];
  EXPECT_NEAR(b[2], c[2] + config.ball_radius, 1e-3) << "resting on the floor";
  EXPECT_LT(std::hypot(b[0] - c[0], b[1] - c[1]), config.container_inner_half_width);
}

TEST(ArmEnvTest, ScriptedPushPutsTheBallInTheHoleInMostTrials) {
  ArmTaskConfig config;
  const int n = 20;
  auto env = ShippedEnv("manipulator/ball_pushing", n, 1, &config);
  env->Reset(21);
  std::vector<float> actions(n * kArmActDim);
  std::vector<int> reached(n, 0), fell(n, 0), ended(n, 0);
  for (int s = 0; s < env->max_episode_steps(); ++s) {
    ASSERT_TRUE(env->ScriptedActions("scripted:push", actions));
    env->Step(actions);
    for (int i = 0; i < n; ++i) {
      if (ended[i]) continue;
      const double* b = &env->ball_pos()[i * 3];
      if (Distance(b, config.hole_pos.data()) <= 0.12) reached[i] = 1;  // the task's Goal 1
      if (b[2] < 0.2) fell[i] = 1;                                      // Goal 2 violated
      if (env->terminated()[i] || env->truncated()[i]) ended[i] = 1;
    }
  }
  int success = 0;
  for (int i = 0; i < n; ++i) success += reached[i] && !fell[i];
  EXPECT_GE(success, 16) << "of " << n;
}

TEST(ArmEnvTest, ScriptedPushExistsOnlyOnTheTable) {
  auto table = ShippedEnv("manipulator/ball_pushing", 1);
  auto tray = ShippedEnv("manipulator/ball_balancing", 1);
  EXPECT_EQ(table->ScriptedPolicyNames(),
            (std::vector<std::string>{"scripted:hold", "scripted:push", "scripted:zero"}));
  EXPECT_EQ(tray->ScriptedPolicyNames(),
            (std::vector<std::string>{"scripted:hold", "scripted:zero"}));
  std::vector<float> actions(kArmActDim);
  EXPECT_FALSE(tray->ScriptedActions("scripted:push", actions));
}

// --- tunnelling -----------------------------------------------------------------

// The fastest the ball can meet a surface: free fall from the 1.5 m spawn
// height to the ground (5.4 m/s) plus the tool rushing up towards it (the
// TCP's top speed with every joint at its limit is about 2.5 m/s): 8 m/s.
constexpr double kWorstClosingSpeed = 8.0;

// Shoots the ball at `speed` along dir from `from`, with the arm held still;
// returns the ball's position after 0.5 s.
std::array<double, 3> Shoot(ArmEnv& env, const std::array<double, 3>& from,
                            const std::array<double, 3>& dir, double speed) {
  env.Reset(2);
  const double vel[3] = {dir[0] * speed, dir[1] * speed, dir[2] * speed};
  env.SetBallState(0, from.data(), vel);
  std::vector<float> actions(kArmActDim, 0.0f);
  for (int s = 0; s < 30 && !env.terminated()[0]; ++s) env.Step(actions);
  return {env.ball_pos()[0], env.ball_pos()[1], env.ball_pos()[2]};
}

TEST(ArmTunnellingTest, TheBallCannotPassThroughTheBasketAtItsWorstSpeed) {
  ArmTaskConfig config;
  auto env = ShippedEnv("manipulator/ball_catching", 1, 1, &config);
  const std::array<double, 3> c = env->tool_frame(0).p;
  // down onto the floor, from just above the rim
  for (double dx : {0.0, 0.02, -0.03}) {
    const auto end = Shoot(*env, {c[0] + dx, c[1], c[2] + 0.09}, {0, 0, -1}, kWorstClosingSpeed);
    EXPECT_GT(end[2], c[2]) << "through the floor at dx " << dx;
  }
  // sideways into each wall from the centre
  for (int axis : {0, 1}) {
    for (double sign : {-1.0, 1.0}) {
      std::array<double, 3> dir = {0, 0, 0};
      dir[axis] = sign;
      const auto end = Shoot(*env, {c[0], c[1], c[2] + 0.02}, dir, 4.0);
      EXPECT_LT(std::abs(end[axis] - c[axis]), config.container_inner_half_width)
          << "through a wall, axis " << axis << " sign " << sign;
    }
  }
}

TEST(ArmTunnellingTest, TheBallCannotPassThroughTheTrayAtItsWorstSpeed) {
  ArmTaskConfig config;
  auto env = ShippedEnv("manipulator/ball_balancing", 1, 1, &config);
  const std::array<double, 3> c = env->tool_frame(0).p;
  for (double dx : {0.0, 0.1, -0.2}) {
    const auto end = Shoot(*env, {c[0] + dx, c[1], c[2] + 0.05}, {0, 0, -1}, kWorstClosingSpeed);
    EXPECT_GT(end[2], c[2]) << "through the tray at dx " << dx;
  }
}

TEST(ArmTunnellingTest, TheBallCannotPassThroughTheTableOrTheGripper) {
  ArmTaskConfig config;
  auto env = ShippedEnv("manipulator/ball_pushing", 1, 1, &config);
  const auto end = Shoot(*env, {0.5, 0.0, 0.5}, {0, 0, -1}, kWorstClosingSpeed);
  EXPECT_GT(end[2], config.table_top_z) << "through the table top";
  // into the hole's floor
  const auto in_hole = Shoot(*env, {1.0, 0.0, 0.38}, {0, 0, -1}, kWorstClosingSpeed);
  EXPECT_GT(in_hole[2], config.hole_floor_z) << "through the hole's floor";
  // against the gripper's fingers, across their 2 cm thickness
  env->Reset(2);
  const Frame tcp = env->pose(0).tcp;
  const std::array<double, 3> finger = tcp.Apply({0.0, 0.025, -0.02});
  const std::array<double, 3> across = tcp.Axis(0);
  std::array<double, 3> from;
  for (int k = 0; k < 3; ++k) from[k] = finger[k] - across[k] * 0.08;
  const auto hit = Shoot(*env, from, across, 4.0);
  double past = 0.0;  // how far beyond the finger's plane the ball went along `across`
  for (int k = 0; k < 3; ++k) past += (hit[k] - finger[k]) * across[k];
  EXPECT_LT(past, 0.0) << "through a finger";
}

// --- blocking: the arm cannot enter the table or the ground ----------------------

// Actions that move every env's TCP at the velocity vel(i) (3, m/s) as
// far as full actions allow: damped least squares on the Jacobian's linear
// rows, dq = J^T (J J^T + 1e-4 I)^-1 v, the targets moved by dq per second.
void VelocityActions(const ArmEnv& env, const std::function<std::array<double, 3>(int)>& vel,
                     std::span<float> actions) {
  for (int i = 0; i < env.num_envs(); ++i) {
    std::array<double, 6 * kArmJoints> jac;
    TcpJacobian(env.pose(i), &jac);
    double a[9];  // J J^T + 1e-4 I, (3 x 3)
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        double sum = r == c ? 1e-4 : 0.0;
        for (int j = 0; j < kArmJoints; ++j)
          sum += jac[r * kArmJoints + j] * jac[c * kArmJoints + j];
        a[r * 3 + c] = sum;
      }
    }
    const std::array<double, 3> v = vel(i);
    // Cramer's rule for a y = v
    auto det = [](const double* m) {
      return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
             m[2] * (m[3] * m[7] - m[4] * m[6]);
    };
    const double d = det(a);
    double y[3];
    for (int k = 0; k < 3; ++k) {
      double m[9];
      std::copy_n(a, 9, m);
      for (int r = 0; r < 3; ++r) m[r * 3 + k] = v[r];
      y[k] = det(m) / d;
    }
    for (int j = 0; j < kArmJoints; ++j) {
      double dq = 0.0;
      for (int r = 0; r < 3; ++r) dq += jac[r * kArmJoints + j] * y[r];
      actions[i * kArmActDim + j] =
          static_cast<float>(std::clamp(dq / env.model().action_scale, -1.0, 1.0));
    }
  }
}

// Over the table's solid top (x = 0.55), then straight down at `down` m/s.
std::array<double, 3> OverTheTableThenDown(const ArmEnv& env, int i, int step, double down = 1.0) {
  const std::array<double, 3>& p = env.pose(i).tcp.p;
  const double vx = std::clamp(4.0 * (0.55 - p[0]), -1.0, 1.0);
  const double vy = std::clamp(-4.0 * p[1], -1.0, 1.0);
  return {vx, vy, step < 40 ? 0.0 : -down};
}

// The lowest corner of the gripper's outline (the hand and the two fingers,
// GripperGeometry in the TCP frame), in the world frame.
std::array<double, 3> LowestGripperCorner(const ArmEnv& env, int i) {
  const GripperGeometry g;
  const double flange = -env.model().tcp_d;
  struct Box {
    double sx, sy, sz, cx, cy, cz;
  };
  const double finger_z = flange + g.finger_base + 0.5 * g.finger_length;
  const double finger_y = g.finger_opening + 0.5 * g.finger_width;
  const Box boxes[] = {
      {g.hand_depth, g.hand_width, g.hand_length, 0, 0, flange + 0.5 * g.hand_length},
      {g.finger_depth, g.finger_width, g.finger_length, 0, finger_y, finger_z},
      {g.finger_depth, g.finger_width, g.finger_length, 0, -finger_y, finger_z}};
  std::array<double, 3> lowest = {0, 0, 1e9};
  for (const Box& b : boxes) {
    for (int corner = 0; corner < 8; ++corner) {
      const std::array<double, 3> local = {b.cx + ((corner & 1) ? 0.5 : -0.5) * b.sx,
                                           b.cy + ((corner & 2) ? 0.5 : -0.5) * b.sy,
                                           b.cz + ((corner & 4) ? 0.5 : -0.5) * b.sz};
      const std::array<double, 3> w = env.pose(i).tcp.Apply(local);
      if (w[2] < lowest[2]) lowest = w;
    }
  }
  return lowest;
}

TEST(ArmBlockingTest, AHandDrivenDownStopsOnTheTableTop) {
  ArmTaskConfig config;
  const int n = 8;
  auto env = ShippedEnv("manipulator/ball_pushing", n, 1, &config);
  env->Reset(3);
  // the ball out of the way (in the hole), so that only the table stops the hand
  const double away[3] = {1.025, 0.0, 0.34}, still[3] = {0, 0, 0};
  std::vector<float> actions(n * kArmActDim);
  double lowest = 1e9;
  for (int s = 0; s < 160; ++s) {
    for (int i = 0; i < n; ++i) env->SetBallState(i, away, still);
    VelocityActions(
        *env, [&](int i) { return OverTheTableThenDown(*env, i, s); }, actions);
    env->Step(actions);
    if (s < 40) continue;
    for (int i = 0; i < n; ++i) {
      const std::array<double, 3>& tcp = env->pose(i).tcp.p;
      ASSERT_TRUE(config.table_top_x.Contains(tcp[0]) && config.table_top_y.Contains(tcp[1]))
          << "env " << i << " is not over the table top at step " << s;
      const double tip = LowestGripperCorner(*env, i)[2];
      ASSERT_GE(tip, config.table_top_z - 2.0 * kArmSlop) << "env " << i << " step " << s;
      lowest = std::min(lowest, tip);
    }
  }
  // the hand did come down to the table and was stopped there
  EXPECT_LT(lowest, config.table_top_z + 0.005);
  for (int i = 0; i < n; ++i) EXPECT_GT(env->blocked_joint_steps(i), 0) << "env " << i;
}

// The fastest the ball moves on the table top while a hand comes down on it
// at `down` m/s (the ball placed under the gripper's lowest corner, 1 cm below
// it); fails the test if the hand presses the ball into the table.
double FastestBallUnderAHandComingDown(double down) {
  ArmTaskConfig config;
  const int n = 4;
  auto env = ShippedEnv("manipulator/ball_pushing", n, 1, &config);
  env->Reset(5);
  std::vector<float> actions(n * kArmActDim);
  const double away[3] = {1.025, 0.0, 0.34}, still[3] = {0, 0, 0};  // in the hole
  double fastest = 0.0;
  std::vector<int> placed(n, 0);
  for (int s = 0; s < 160; ++s) {
    for (int i = 0; i < n; ++i) {
      if (placed[i]) continue;
      const std::array<double, 3> low = LowestGripperCorner(*env, i);
      if (s >= 40 && low[2] < config.table_top_z + 2.0 * config.ball_radius + 0.01) {
        // the ball resting on the table right under the gripper's lowest
        // corner, 1 cm below it: the hand comes down on top of it
        const double pos[3] = {low[0], low[1], config.table_top_z + config.ball_radius};
        env->SetBallState(i, pos, still);
        placed[i] = 1;
      } else {
        env->SetBallState(i, away, still);
      }
    }
    VelocityActions(
        *env, [&](int i) { return OverTheTableThenDown(*env, i, s, down); }, actions);
    env->Step(actions);
    for (int i = 0; i < n; ++i) {
      if (!placed[i]) continue;
      const double* v = &env->ball_vel()[i * 3];
      const double* b = &env->ball_pos()[i * 3];
      const double r = config.ball_radius;
      if (b[0] > config.table_top_x.lo + r && b[0] < config.table_top_x.hi - r &&
          b[1] > config.table_top_y.lo + r && b[1] < config.table_top_y.hi - r) {
        // on the table: not pressed into it (a resting ball sinks by less
        // than 1 mm), and not shot out (a ball falling off is faster)
        EXPECT_GE(b[2], config.table_top_z + config.ball_radius - 0.002) << "env " << i;
        const double speed = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        fastest = std::max(fastest, speed);
      }
    }
  }
  return fastest;
}

TEST(ArmBlockingTest, TheHandComingDownOnTheBallDoesNotShootItOut) {
  // The hand comes down at up to 1 m/s and kicks the ball aside at up to
  // about 1 m/s. Without the ball blocking the hand, one of these envs
  // pressed the ball 6 mm into the table and shot it out at 4.5 m/s.
  EXPECT_LT(FastestBallUnderAHandComingDown(1.0), 1.5);
}

TEST(ArmBlockingTest, AHandComingDownFastOnTheBallDoesNotShootItOut) {
  // At 1.6 m/s the hand moves 13 mm per physics step: at the new pose its
  // corner is already past the edge of the ball's upper cap. Judged there,
  // the hand was not blocked and ODE squeezed the ball out at several times
  // the hand's speed (a trained pushing policy did it on purpose, at up to
  // 6.8 m/s); judged by where the corner entered the ball, it is blocked.
  EXPECT_LT(FastestBallUnderAHandComingDown(1.6), 2.0);
}

// --- the ground: the basket and the tray stop there, catching ends there ----------

// The lowest point of env i's tool (the basket's outline or the tray's
// cylinder), computed here without ODE.
double LowestToolPoint(const ArmEnv& env, int i) {
  const ArmTaskConfig& c = env.config();
  const Frame& tool = env.tool_frame(i);
  if (c.scene == ArmScene::kPlate) {
    // a flat cylinder, its top at the tool's origin: its lowest point lies
    // on the rim of the face that is lower
    const double up = std::abs(tool.r[8]);  // the cylinder's axis, z component
    const double centre = tool.Apply({0, 0, -0.5 * c.tray_thickness})[2];
    return centre - 0.5 * c.tray_thickness * up -
           c.tray_radius * std::sqrt(std::max(0.0, 1.0 - up * up));
  }
  // the basket: the floor and the walls fill the box
  // [-e, e] x [-e, e] x [-floor, wall height] to its corners
  const double e = c.container_inner_half_width + c.container_wall_thickness;
  double lowest = 1e9;
  for (int corner = 0; corner < 8; ++corner) {
    const std::array<double, 3> local = {
        (corner & 1) ? e : -e, (corner & 2) ? e : -e,
        (corner & 4) ? c.container_wall_height : -c.container_floor_thickness};
    lowest = std::min(lowest, tool.Apply(local)[2]);
  }
  return lowest;
}

// The lowest point of env i's arm: its tool and the capsules around the
// forearm, the wrist and the last link (sim/arm/arm_scenes.h).
double LowestArmPoint(const ArmEnv& env, int i) {
  const ArmModel& m = env.model();
  const ArmPose& pose = env.pose(i);
  struct Segment {
    int frame;
    std::array<double, 3> a, b;  // its ends in the link frame
    double radius;
  };
  const Segment segments[] = {
      {4, {0, 0, -m.dh_d[4] + kForearmRadius}, {0, 0, -kForearmRadius}, kForearmRadius},
      {5, {0, 0, 0}, {m.dh_a[6], 0, 0}, kWristRadius},
      {6, {0, 0, 0}, {0, 0, m.flange_d}, kFlangeRadius}};
  double lowest = LowestToolPoint(env, i);
  for (const Segment& s : segments) {
    const Frame& f = pose.joint[s.frame];
    lowest = std::min(lowest, std::min(f.Apply(s.a)[2], f.Apply(s.b)[2]) - s.radius);
  }
  return lowest;
}

// Actions that move the TCP to x = 0.5, y = 0 and down at 1 m/s.
void ForwardAndDown(const ArmEnv& env, std::span<float> actions) {
  VelocityActions(
      env,
      [&](int i) -> std::array<double, 3> {
        const std::array<double, 3>& p = env.pose(i).tcp.p;
        return {std::clamp(4.0 * (0.5 - p[0]), -1.0, 1.0), std::clamp(-4.0 * p[1], -1.0, 1.0),
                -1.0};
      },
      actions);
}

// Where the ball is kept while the arm goes down: behind the base, 1.5 m
// up, out of every tool's way (it falls for one step, then is put back).
constexpr double kBallAway[3] = {-0.6, 0.0, 1.5};
constexpr double kBallStill[3] = {0.0, 0.0, 0.0};

TEST(ArmBlockingTest, TheBasketAndTheTrayDrivenDownStopAtTheGround) {
  for (const char* id : {"manipulator/ball_catching", "manipulator/ball_balancing"}) {
    ArmTaskConfig config = ShippedConfig(id);
    // no termination: only the ground stops the tool
    config.terminate_ball_z_below = -kUnbounded;
    config.terminate_ball_tool_distance_above = kUnbounded;
    config.terminate_arm_touching_ground = false;
    const int n = 4;
    ArmEnv env(ArmModel{}, config, {.num_envs = n});
    env.Reset(11);
    std::vector<float> actions(n * kArmActDim);
    std::vector<double> lowest_tool(n, 1e9);
    for (int s = 0; s < 240; ++s) {
      for (int i = 0; i < n; ++i) env.SetBallState(i, kBallAway, kBallStill);
      ForwardAndDown(env, actions);
      env.Step(actions);
      for (int i = 0; i < n; ++i) {
        ASSERT_FALSE(env.terminated()[i] || env.truncated()[i]) << id << " env " << i;
        // no part of the arm deeper than the slop and a bisection's gap
        ASSERT_GE(LowestArmPoint(env, i), -2.0 * kArmSlop) << id << " env " << i << " step " << s;
        lowest_tool[i] = std::min(lowest_tool[i], LowestToolPoint(env, i));
      }
    }
    for (int i = 0; i < n; ++i) {
      // the tool itself came down to the ground and was held there
      EXPECT_LT(lowest_tool[i], 0.005) << id << " env " << i;
      EXPECT_GT(env.blocked_joint_steps(i), 0) << id << " env " << i;
    }
  }
}

TEST(ArmTerminationTest, CatchingEndsWhenTheArmTouchesTheGroundAndNotBefore) {
  EXPECT_FALSE(ShippedConfig("manipulator/ball_balancing").terminate_arm_touching_ground);
  ArmTaskConfig config;
  const int n = 4;
  auto env = ShippedEnv("manipulator/ball_catching", n, 1, &config);
  ASSERT_TRUE(config.terminate_arm_touching_ground);
  ASSERT_EQ(config.terminate_ball_tool_distance_above, kUnbounded);  // the ball may stay away
  env->Reset(11);
  std::vector<float> actions(n * kArmActDim);
  std::vector<int> ended(n, -1);
  for (int s = 0; s < 240; ++s) {
    for (int i = 0; i < n; ++i) env->SetBallState(i, kBallAway, kBallStill);
    ForwardAndDown(*env, actions);
    env->Step(actions);
    for (int i = 0; i < n; ++i) {
      if (ended[i] >= 0) continue;
      const double low = LowestArmPoint(*env, i);
      if (env->terminated()[i]) {
        ended[i] = s;
        // it ended at the ground (the arm, driven down, stays as low as
        // where it touched in an earlier substep)
        EXPECT_LT(low, kGroundTouchGap + 1e-3) << "env " << i << " step " << s;
      } else {
        // above the gap in the step's last substep: not touching
        ASSERT_GT(low, kGroundTouchGap - 1e-5) << "env " << i << " step " << s;
      }
    }
  }
  for (int i = 0; i < n; ++i) {
    EXPECT_GE(ended[i], 30) << "env " << i << " went down and touched the ground";
  }
}

// --- determinism -----------------------------------------------------------------

TEST(ArmEnvTest, SameSeedGivesTheSameTraceOnOneAndTwoThreads) {
  for (const char* id : {"manipulator/ball_catching", "manipulator/ball_pushing"}) {
    std::vector<std::vector<double>> traces;
    for (int threads : {1, 2}) {
      auto env = ShippedEnv(id, 6, threads);
      env->Reset(77);
      base::Rng rng(4);
      std::vector<double> trace;
      std::vector<float> actions(6 * kArmActDim);
      for (int s = 0; s < 200; ++s) {
        for (float& a : actions) a = static_cast<float>(rng.Uniform(-1.0, 1.0));
        env->Step(actions);
        trace.insert(trace.end(), env->observables().data().begin(),
                     env->observables().data().end());
        trace.insert(trace.end(), env->policy_obs().begin(), env->policy_obs().end());
        for (uint8_t t : env->terminated()) trace.push_back(t);
        env->ResetDone();
      }
      traces.push_back(std::move(trace));
    }
    EXPECT_EQ(traces[0], traces[1]) << id;
  }
}

// --- task files ----------------------------------------------------------------

TEST(ArmTaskTest, ShippedTasksBuildThroughMakeTaskEnv) {
  for (const char* id :
       {"manipulator/ball_catching", "manipulator/ball_balancing", "manipulator/ball_pushing"}) {
    auto made = MakeTaskEnv(LoadOrDie(id), 3, 1);
    ASSERT_TRUE(made) << id << ": " << made.error();
    const auto& env = *made;
    EXPECT_EQ(env->act_dim(), 7);
    EXPECT_EQ(env->max_episode_steps(), 300);
    EXPECT_NEAR(env->control_dt(), 1.0 / 60.0, 1e-12);
    // the evaluation-only `actions` follows the task's observables
    const auto& fields = env->layout().fields();
    ASSERT_FALSE(fields.empty());
    EXPECT_EQ(fields.back().name, "actions");
    EXPECT_EQ(fields.back().dim, 7);
  }
}

TEST(ArmTaskTest, ActionsAreRecordedAsAnEvaluationOnlySignal) {
  auto env = ShippedEnv("manipulator/ball_balancing", 2);
  std::vector<float> actions = {0.5f, -2.0f, 0, 0, 0, 0, 0.25f, 0, 0, 0, 0, 0, 0, 0};
  env->Step(actions);
  const int field = *env->layout().Find("actions");
  EXPECT_EQ(env->observables().Component(field, 0)[0], 0.5);
  EXPECT_EQ(env->observables().Component(field, 1)[0], -1.0) << "clamped";
  EXPECT_EQ(env->observables().Component(field, 6)[0], 0.25);
}

TEST(ArmTaskTest, BallStartPosIsWhereTheBallWasPlacedAndStaysThere) {
  auto env = ShippedEnv("manipulator/ball_pushing", 3);
  env->Reset(5);
  const int field = *env->layout().Find("ball_start_pos");
  std::vector<double> start(9);
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      start[i * 3 + k] = env->observables().Component(field, k)[i];
      EXPECT_EQ(start[i * 3 + k], env->ball_pos()[i * 3 + k]) << "env " << i;
    }
  }
  // the scripted pusher moves the ball; its start position stays
  std::vector<float> actions(3 * kArmActDim);
  for (int s = 0; s < 120; ++s) {
    ASSERT_TRUE(env->ScriptedActions("scripted:push", actions));
    env->Step(actions);
  }
  double moved = 0.0;
  for (int i = 0; i < 3; ++i) {
    moved = std::max(moved, Distance(&start[i * 3], &env->ball_pos()[i * 3]));
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(env->observables().Component(field, k)[i], start[i * 3 + k]) << "env " << i;
    }
  }
  EXPECT_GT(moved, 0.1) << "the test must see a ball that moved";
}

std::string MisfitError(const std::string& env_toml_lines) {
  tasks::TaskSpec spec = LoadOrDie("manipulator/ball_catching");
  tasks::LoadResult patch = tasks::LoadTaskFromString(
      "id = \"manipulator/x\"\nrobot = \"manipulator\"\ntitle = \"x\"\n[prompt]\n"
      "environment = \"e\"\ngoals = [\"g\"]\n[[observables]]\nname = \"ball_pos\"\n"
      "type = \"vec3\"\nmeaning = \"m\"\n[env]\n" +
          env_toml_lines,
      "patch.toml");
  if (!patch.spec) return "task did not load: " + patch.errors[0].message;
  auto env = MakeTaskEnv(*patch.spec, 1, 1);
  return env ? "" : env.error();
}

TEST(ArmTaskTest, MisfittingEnvSettingsGetClearErrors) {
  EXPECT_EQ(MisfitError("container_nominal_pos = [0.35, 0.0, 0.88]\n"), "");
  EXPECT_NE(MisfitError("").find("needs a scene"), std::string::npos);
  EXPECT_NE(MisfitError("container_nominal_pos = [0.35, 0, 0.88]\ntray_radius = 0.2\n")
                .find("more than one scene"),
            std::string::npos);
  EXPECT_NE(MisfitError("tray_nominal_pos = [0.35, 0, 1]\nball_radus = 0.02\n")
                .find("no setting `ball_radus`"),
            std::string::npos);
  EXPECT_NE(MisfitError("tray_nominal_pos = [0.35, 0, 1]\narm_start_q = [0, 0, 0, 0, 0, 0, 0]\n")
                .find("joint 4 at 0 rad is outside its limits"),
            std::string::npos);
  EXPECT_NE(MisfitError("tray_nominal_pos = [0.35, 0, 1]\narm_start_q = [0, 0, 0]\n")
                .find("`arm_start_q` must be a list of 7 numbers"),
            std::string::npos);
  EXPECT_NE(MisfitError("table_top_z = 0.4\nhole_floor_z = 0.5\n").find("0 < floor < top"),
            std::string::npos);
  EXPECT_NE(
      MisfitError("tray_nominal_pos = [0.35, 0, 1]\nphysics_substeps = 2.5\n").find("whole number"),
      std::string::npos);
  EXPECT_NE(MisfitError("container_nominal_pos = [0.35, 0, 0.88]\n"
                        "terminate_arm_touching_ground = 1\n")
                .find("`terminate_arm_touching_ground` must be true or false"),
            std::string::npos);
}

TEST(ArmTaskTest, ObservablesOfAnotherSceneAreRefused) {
  tasks::LoadResult loaded = tasks::LoadTaskFromString(
      "id = \"manipulator/x\"\nrobot = \"manipulator\"\ntitle = \"x\"\n[prompt]\n"
      "environment = \"e\"\ngoals = [\"g\"]\n[[observables]]\nname = \"tray_pos\"\n"
      "type = \"vec3\"\nmeaning = \"m\"\n[[observables]]\nname = \"ball_spin\"\n"
      "type = \"vec3\"\nmeaning = \"m\"\n[env]\ncontainer_nominal_pos = [0.35, 0, 0.88]\n",
      "x.toml");
  ASSERT_TRUE(loaded.spec);
  auto made = MakeTaskEnv(*loaded.spec, 1, 1);
  ASSERT_FALSE(made);
  const std::string error = made.error();
  EXPECT_NE(error.find("`tray_pos` does not exist in the basket"), std::string::npos) << error;
  EXPECT_NE(error.find("no observable `ball_spin`"), std::string::npos) << error;
}

}  // namespace
}  // namespace rewardc::sim::arm
