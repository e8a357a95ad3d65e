// Behaviour of the quadcopter model, env and scripted controllers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "sim/quadcopter/quadcopter.h"
#include "sim/quadcopter/quadcopter_controllers.h"
#include "sim/quadcopter/quadcopter_env.h"
#include "tasks/task_spec.h"

namespace rewardc::sim {
namespace {

// A model without drag or noise, for checks against closed-form motion.
QuadcopterModel IdealModel() {
  QuadcopterModel model;
  model.linear_drag = 0.0;
  model.angular_drag = 0.0;
  model.thrust_noise = 0.0;
  return model;
}

// The same action on every rotor of every env.
std::vector<float> Uniform(const QuadcopterEnv& env, float a) {
  return std::vector<float>(env.num_envs() * kQuadcopterActDim, a);
}

float HoverAction(const QuadcopterModel& model) {
  return static_cast<float>(2.0 * model.hover_command() - 1.0);
}

double Distance(const double* a, const double* b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

TEST(QuadcopterModelTest, ConstantsMatchTheUpstreamCrazyflie) {
  QuadcopterModel model;
  EXPECT_NEAR(model.max_rotor_thrust(), 9.81 * 0.028 * 1.9 / 4.0, 1e-12);
  EXPECT_NEAR(4.0 * model.max_rotor_thrust() * model.hover_command(), model.mass * model.gravity,
              1e-12);
}

// Four thrusts to four outputs is invertible only with rotor drag torque (a
// task may set it; the default, as upstream, has none).
TEST(QuadcopterModelTest, MixInverseUndoesMixForward) {
  QuadcopterModel model;
  model.yaw_torque_per_thrust = 0.0251;
  const double thrust[4] = {0.05, 0.07, 0.02, 0.11};
  double total = 0.0;
  double torque[3];
  MixForward(model, thrust, &total, torque);
  double back[4];
  MixInverse(model, total, torque, back);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(back[k], thrust[k], 1e-15);
}

TEST(QuadcopterModelTest, EqualThrustsGiveNoTorque) {
  QuadcopterModel model;
  const double thrust[4] = {0.1, 0.1, 0.1, 0.1};
  double total = 0.0;
  double torque[3];
  MixForward(model, thrust, &total, torque);
  EXPECT_NEAR(total, 0.4, 1e-15);
  for (double t : torque) EXPECT_EQ(t, 0.0);
}

TEST(QuadcopterEnvTest, FreeFallWithZeroThrustMatchesGravity) {
  QuadcopterTaskConfig config = HoveringConfig();
  config.safe_box_min[2] = -100.0;  // let it fall
  QuadcopterEnv env(IdealModel(), config, {});
  const std::vector<float> off = Uniform(env, -1.0f);
  const double g = env.model().gravity;
  for (int step = 1; step <= 40; ++step) {
    env.Step(off);
    const double t = step * env.control_dt();
    // constant acceleration: the integrator's velocity is exact, its position
    // is off by at most g t h / 2 (h the physics step)
    EXPECT_NEAR(env.linvel()[2], -g * t, 1e-9);
    EXPECT_NEAR(env.pos()[2], 1.0 - 0.5 * g * t * t, 0.5 * g * t * 0.005 + 1e-9);
    EXPECT_EQ(env.pos()[0], 0.0);
    EXPECT_EQ(env.pos()[1], 0.0);
  }
  EXPECT_EQ(env.terminated()[0], 0);
}

TEST(QuadcopterEnvTest, FreeFallWithDragApproachesTerminalVelocity) {
  QuadcopterTaskConfig config = HoveringConfig();
  config.safe_box_min[2] = -1000.0;
  QuadcopterModel model = IdealModel();
  model.linear_drag = 0.05;
  QuadcopterEnv env(model, config, {});
  const std::vector<float> off = Uniform(env, -1.0f);
  for (int step = 0; step < 100; ++step) env.Step(off);
  // v(t) = -(m g / c) (1 - exp(-c t / m))
  const double c_over_m = model.linear_drag / model.mass;
  const double expected = -(model.gravity / c_over_m) * (1.0 - std::exp(-c_over_m * 1.0));
  EXPECT_NEAR(env.linvel()[2], expected, 0.01 * std::abs(expected));
}

TEST(QuadcopterEnvTest, HoverCommandBalancesGravity) {
  const QuadcopterModel model = IdealModel();
  QuadcopterEnv env(model, HoveringConfig(), {});
  const std::vector<float> hover = Uniform(env, HoverAction(model));
  // the motors spin up from rest, so the copter first picks up some sinking
  // speed: with speed s(t) = s_inf (1 - exp(-t / tau)) the thrust falls short
  // of the weight by an integral of 1.5 tau seconds of gravity
  for (int step = 0; step < 50; ++step) env.Step(hover);
  const double vz_settled = env.linvel()[2];
  EXPECT_NEAR(vz_settled, -1.5 * model.motor_time_constant * model.gravity, 0.05);
  for (int step = 0; step < 100; ++step) env.Step(hover);
  // once the motors have settled the net force is zero: velocity is constant
  EXPECT_NEAR(env.linvel()[2], vz_settled, 1e-4);
  // symmetric thrusts: no rotation, no sideways motion
  EXPECT_NEAR(env.quat()[0], 1.0, 1e-12);
  for (int k = 1; k < 4; ++k) EXPECT_NEAR(env.quat()[k], 0.0, 1e-12);
  EXPECT_NEAR(env.pos()[0], 0.0, 1e-12);
  EXPECT_NEAR(env.pos()[1], 0.0, 1e-12);
}

// Upstream's thrust frame (R^T e_z, applied at the rotors) agrees with the
// body z axis while the copter is level and mirrors the horizontal push once it
// tilts: a nose-down copter (body z leaning toward +x) drifts toward -x.
TEST(QuadcopterEnvTest, TransposedThrustFrameMirrorsTheHorizontalPush) {
  QuadcopterModel body_z = IdealModel();
  QuadcopterModel transposed = IdealModel();
  transposed.thrust_frame = ThrustFrame::kTransposedR;
  QuadcopterEnv a(body_z, HoveringConfig(), {});
  QuadcopterEnv b(transposed, HoveringConfig(), {});
  const float hover = HoverAction(body_z);
  const std::vector<float> level = Uniform(a, hover);
  for (int step = 0; step < 20; ++step) {
    a.Step(level);
    b.Step(level);
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(a.pos()[k], b.pos()[k], 1e-12);
    EXPECT_NEAR(a.linvel()[k], b.linvel()[k], 1e-12);
  }
  // back rotors (1, 2) a little stronger: a torque about +y tips body z toward +x
  const std::vector<float> pitch = {hover, hover + 0.02f, hover + 0.02f, hover};
  for (int step = 0; step < 5; ++step) {
    a.Step(pitch);
    b.Step(pitch);
  }
  for (int step = 0; step < 30; ++step) {
    a.Step(level);
    b.Step(level);
  }
  // rot() is row-major R: element (0, 2) is the x component of body z
  ASSERT_GT(a.rot()[2], 0.01);
  ASSERT_GT(b.rot()[2], 0.01);
  EXPECT_GT(a.linvel()[0], 0.01);
  EXPECT_LT(b.linvel()[0], -0.01);
}

// actions_observable = "raw": the reward sees the policy's output before the
// clamp, as upstream's rewards do; the rotors still get the clamped command.
TEST(QuadcopterEnvTest, RawActionsObservableKeepsThePolicyOutput) {
  const QuadcopterModel model = IdealModel();
  QuadcopterTaskConfig raw_config = HoveringConfig();
  raw_config.raw_actions_observable = true;
  QuadcopterEnv clamped(model, HoveringConfig(), {});
  QuadcopterEnv raw(model, raw_config, {});
  const std::vector<float> action = {2.5f, -3.0f, 0.25f, 1.0f};
  for (int step = 0; step < 10; ++step) {
    clamped.Step(action);
    raw.Step(action);
  }
  for (int k = 0; k < 3; ++k) EXPECT_EQ(clamped.pos()[k], raw.pos()[k]);
  const double expect_clamped[4] = {1.0, -1.0, 0.25, 1.0};
  const double expect_raw[4] = {2.5, -3.0, 0.25, 1.0};
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(clamped.last_action()[k], expect_clamped[k]);
    EXPECT_EQ(raw.last_action()[k], expect_raw[k]);
  }
}

TEST(QuadcopterEnvTest, MoreThanHoverThrustClimbsLessSinks) {
  const QuadcopterModel model = IdealModel();
  const float hover = HoverAction(model);
  QuadcopterEnv level(model, HoveringConfig(), {});
  QuadcopterEnv up(model, HoveringConfig(), {});
  QuadcopterEnv down(model, HoveringConfig(), {});
  for (int step = 0; step < 100; ++step) {
    level.Step(Uniform(level, hover));
    up.Step(Uniform(up, hover + 0.05f));
    down.Step(Uniform(down, hover - 0.05f));
  }
  // +-0.05 action is +-0.025 command, +-4.75 % of the weight: about
  // +-0.47 m/s^2 for the second (a little less while the motors spin up)
  EXPECT_NEAR(up.linvel()[2] - level.linvel()[2], 0.44, 0.04);
  EXPECT_NEAR(down.linvel()[2] - level.linvel()[2], -0.44, 0.04);
}

// Runs one episode per env with a scripted policy, without resets, and counts
// the envs that come within 0.2 m of the target while staying in the box.
int CountHoverSuccesses(ScriptedPolicy policy, const QuadcopterTaskConfig& config, uint64_t seed,
                        int num_threads) {
  QuadcopterEnv env(QuadcopterModel{}, config, {.num_envs = 100, .num_threads = num_threads});
  env.Reset(seed);
  std::vector<float> actions(env.num_envs() * kQuadcopterActDim);
  std::vector<uint8_t> reached(env.num_envs(), 0);
  std::vector<uint8_t> failed(env.num_envs(), 0);
  for (int step = 0; step < env.max_episode_steps(); ++step) {
    policy(env, actions);
    env.Step(actions);
    for (int i = 0; i < env.num_envs(); ++i) {
      if (failed[i]) continue;
      if (env.terminated()[i]) failed[i] = 1;
      if (Distance(&env.pos()[i * 3], &env.target_pos()[i * 3]) <= 0.2) reached[i] = 1;
    }
  }
  int successes = 0;
  for (int i = 0; i < env.num_envs(); ++i) {
    EXPECT_TRUE(failed[i] || env.truncated()[i]) << "env " << i << " ran to the time-out";
    if (reached[i] && !failed[i]) ++successes;
  }
  return successes;
}

TEST(QuadcopterControllerTest, HoverControllerReachesHoveringTargets) {
  EXPECT_GE(CountHoverSuccesses(&HoverPolicy, HoveringConfig(), 7, 2), 95);
}

TEST(QuadcopterControllerTest, HoverControllerCrossesTheWindField) {
  EXPECT_GE(CountHoverSuccesses(&HoverPolicy, WindFieldConfig(), 11, 2), 95);
}

TEST(QuadcopterControllerTest, ZeroPolicySinksAndFails) {
  EXPECT_LT(CountHoverSuccesses(&ZeroPolicy, HoveringConfig(), 7, 2), 5);
  // half command on every rotor carries 0.95 of the weight: the copter
  // sinks out of the box (z < 0.5) well before the time-out
  QuadcopterEnv env(QuadcopterModel{}, HoveringConfig(), {});
  std::vector<float> actions(kQuadcopterActDim);
  int steps = 0;
  while (!env.terminated()[0] && steps < env.max_episode_steps()) {
    ZeroPolicy(env, actions);
    env.Step(actions);
    ++steps;
  }
  EXPECT_EQ(env.terminated()[0], 1);
  EXPECT_LT(env.pos()[2], 0.5);
}

TEST(QuadcopterControllerTest, HoverControllerTracksVelocity) {
  QuadcopterEnv env(QuadcopterModel{}, VelocityTrackingConfig(), {.num_envs = 100});
  env.Reset(3);
  std::vector<float> actions(env.num_envs() * kQuadcopterActDim);
  std::vector<uint8_t> ok(env.num_envs(), 1);
  for (int step = 1; step <= env.max_episode_steps(); ++step) {
    HoverPolicy(env, actions);
    env.Step(actions);
    for (int i = 0; i < env.num_envs(); ++i) {
      if (env.terminated()[i] || std::abs(env.pos()[i * 3 + 2] - 1.0) > 0.2) ok[i] = 0;
      // after 1 s of acceleration the velocity error stays below 0.2 m/s
      if (step > 100 && Distance(&env.linvel()[i * 3], &env.target_vel()[i * 3]) > 0.2) ok[i] = 0;
    }
  }
  int successes = 0;
  for (uint8_t s : ok) successes += s;
  EXPECT_GE(successes, 95);
}

TEST(QuadcopterControllerTest, FindsPoliciesByName) {
  EXPECT_EQ(FindScriptedPolicy("scripted:hover"), &HoverPolicy);
  EXPECT_EQ(FindScriptedPolicy("scripted:zero"), &ZeroPolicy);
  EXPECT_EQ(FindScriptedPolicy("scripted:nothing"), nullptr);
  EXPECT_EQ(ScriptedPolicyNames(), (std::vector<std::string>{"scripted:hover", "scripted:zero"}));
}

TEST(QuadcopterEnvTest, WindRegionPushesTheCopter) {
  const QuadcopterModel model = IdealModel();
  QuadcopterTaskConfig calm = WindFieldConfig();
  calm.start_pos = {0.0, 0.0, 1.0};  // outside the region 0.2 < x < 0.6
  QuadcopterTaskConfig windy = calm;
  windy.start_pos = {0.4, 0.0, 1.0};  // inside it
  QuadcopterEnv calm_env(model, calm, {});
  QuadcopterEnv windy_env(model, windy, {});
  for (int step = 0; step < 10; ++step) {
    calm_env.Step(Uniform(calm_env, HoverAction(model)));
    windy_env.Step(Uniform(windy_env, HoverAction(model)));
  }
  // 0.1 N on 0.028 kg for 0.1 s, while the copter stays in the region
  EXPECT_EQ(calm_env.linvel()[0], 0.0);
  EXPECT_NEAR(windy_env.linvel()[0], 0.1 / model.mass * 0.1, 1e-9);
  EXPECT_NEAR(windy_env.linvel()[1], 0.0, 1e-12);
}

TEST(QuadcopterEnvTest, LeavingTheBoxBelowTerminates) {
  QuadcopterEnv env(QuadcopterModel{}, HoveringConfig(), {});
  int steps = 0;
  while (env.pos()[2] >= 0.5 && steps < 200) {
    EXPECT_EQ(env.terminated()[0], 0);
    env.Step(Uniform(env, -1.0f));
    ++steps;
  }
  EXPECT_LT(env.pos()[2], 0.5);
  EXPECT_EQ(env.terminated()[0], 1);
  EXPECT_EQ(env.truncated()[0], 0);
}

TEST(QuadcopterEnvTest, LeavingTheBoxAboveTerminates) {
  QuadcopterEnv env(QuadcopterModel{}, HoveringConfig(), {});
  int steps = 0;
  while (env.pos()[2] <= 5.0 && steps < 300) {
    EXPECT_EQ(env.terminated()[0], 0);
    env.Step(Uniform(env, 1.0f));
    ++steps;
  }
  EXPECT_GT(env.pos()[2], 5.0);
  EXPECT_EQ(env.terminated()[0], 1);
}

TEST(QuadcopterEnvTest, TurningUpsideDownTerminates) {
  QuadcopterEnv env(QuadcopterModel{}, HoveringConfig(), {});
  // right rotors (0, 1) at full thrust, left rotors (2, 3) off: a fast roll
  const std::vector<float> roll = {1.0f, 1.0f, -1.0f, -1.0f};
  int steps = 0;
  while (!env.terminated()[0] && steps < 100) {
    env.Step(roll);
    ++steps;
  }
  ASSERT_EQ(env.terminated()[0], 1);
  EXPECT_LT(env.rot()[8], 0.0);  // body z axis points down
  EXPECT_GT(env.pos()[2], 0.5);  // still inside the box
}

TEST(QuadcopterEnvTest, TimeOutTruncates) {
  QuadcopterEnv env(QuadcopterModel{}, HoveringConfig(), {});
  std::vector<float> actions(kQuadcopterActDim);
  for (int step = 1; step <= env.max_episode_steps(); ++step) {
    HoverPolicy(env, actions);
    env.Step(actions);
    ASSERT_EQ(env.terminated()[0], 0);
    EXPECT_EQ(env.truncated()[0], step == env.max_episode_steps() ? 1 : 0);
  }
  EXPECT_EQ(env.max_episode_steps(), 700);
  EXPECT_EQ(env.episode_step()[0], 700);
}

// Runs a batch with noise, a policy and resets, and returns every output.
std::vector<double> Trajectory(int num_threads) {
  QuadcopterEnv env(QuadcopterModel{}, HoveringConfig(),
                    {.num_envs = 37, .num_threads = num_threads});
  env.Reset(42);
  std::vector<float> actions(env.num_envs() * kQuadcopterActDim);
  std::vector<double> out;
  for (int step = 0; step < 300; ++step) {
    HoverPolicy(env, actions);
    // make some envs crash so that resets happen too
    for (int i = 0; i < env.num_envs(); i += 5) actions[i * 4] = step % 50 < 10 ? -1.0f : 1.0f;
    env.Step(actions);
    out.insert(out.end(), env.observables().data().begin(), env.observables().data().end());
    out.insert(out.end(), env.policy_obs().begin(), env.policy_obs().end());
    for (int i = 0; i < env.num_envs(); ++i) out.push_back(env.terminated()[i]);
    env.ResetDone();
    out.insert(out.end(), env.target_pos().begin(), env.target_pos().end());
  }
  return out;
}

TEST(QuadcopterEnvTest, SameSeedGivesIdenticalResultsForAnyThreadCount) {
  const std::vector<double> one = Trajectory(1);
  const std::vector<double> two = Trajectory(2);
  const std::vector<double> three = Trajectory(3);
  ASSERT_EQ(one.size(), two.size());
  ASSERT_EQ(one.size(), three.size());
  EXPECT_EQ(std::memcmp(one.data(), two.data(), one.size() * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(one.data(), three.data(), one.size() * sizeof(double)), 0);
}

TEST(QuadcopterEnvTest, DifferentSeedsDrawDifferentTargets) {
  QuadcopterEnv env(QuadcopterModel{}, HoveringConfig(), {.num_envs = 4});
  env.Reset(1);
  const std::vector<double> first(env.target_pos().begin(), env.target_pos().end());
  env.Reset(2);
  EXPECT_NE(first, std::vector<double>(env.target_pos().begin(), env.target_pos().end()));
  env.Reset(1);
  EXPECT_EQ(first, std::vector<double>(env.target_pos().begin(), env.target_pos().end()));
  for (int i = 0; i < env.num_envs(); ++i) {
    EXPECT_GE(first[i * 3], -2.0);
    EXPECT_LE(first[i * 3], 2.0);
    EXPECT_EQ(first[i * 3 + 2], 2.0);
  }
}

TEST(QuadcopterEnvTest, ResetDoneResetsOnlyFlaggedEnvs) {
  QuadcopterEnv env(QuadcopterModel{}, HoveringConfig(), {.num_envs = 2});
  env.Reset(5);
  const double target1[3] = {env.target_pos()[3], env.target_pos()[4], env.target_pos()[5]};
  // env 0 falls with its motors off, env 1 hovers under the controller
  std::vector<float> actions(2 * kQuadcopterActDim);
  int steps = 0;
  while (!env.terminated()[0]) {
    HoverPolicy(env, actions);
    for (int k = 0; k < 4; ++k) actions[k] = -1.0f;
    env.Step(actions);
    ++steps;
    ASSERT_LT(steps, 200);
  }
  ASSERT_EQ(env.terminated()[1], 0);
  const std::vector<double> pos1(env.pos().begin() + 3, env.pos().end());
  const std::vector<double> vel1(env.linvel().begin() + 3, env.linvel().end());
  const std::vector<float> obs1(env.policy_obs().begin() + env.obs_dim(), env.policy_obs().end());

  env.ResetDone();
  // env 0: back at the start, at rest, with a new episode
  EXPECT_EQ(env.terminated()[0], 0);
  EXPECT_EQ(env.episode_step()[0], 0);
  EXPECT_EQ(env.pos()[0], 0.0);
  EXPECT_EQ(env.pos()[2], 1.0);
  EXPECT_EQ(env.linvel()[2], 0.0);
  EXPECT_EQ(env.rotor_speed()[0], 0.0);
  // env 1: untouched
  EXPECT_EQ(env.episode_step()[1], steps);
  EXPECT_EQ(std::vector<double>(env.pos().begin() + 3, env.pos().end()), pos1);
  EXPECT_EQ(std::vector<double>(env.linvel().begin() + 3, env.linvel().end()), vel1);
  EXPECT_EQ(std::vector<float>(env.policy_obs().begin() + env.obs_dim(), env.policy_obs().end()),
            obs1);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(env.target_pos()[3 + k], target1[k]);
  // the observables of env 0 show the reset state
  const int pos_field = *env.layout().Find("copter_pos");
  EXPECT_EQ(env.observables().Component(pos_field, 2)[0], 1.0);
  EXPECT_EQ(env.observables().Component(pos_field, 2)[1], pos1[2]);
}

TEST(QuadcopterEnvTest, ObservablesFollowTheDeclaredLayout) {
  QuadcopterTaskConfig config = HoveringConfig();
  config.observables = {"actions", "copter_pos", "copter_rot"};  // a subset, reordered
  QuadcopterEnv env(QuadcopterModel{}, config, {.num_envs = 3});
  ASSERT_EQ(env.layout().fields().size(), 3u);
  EXPECT_EQ(env.layout().fields()[0].name, "actions");
  EXPECT_EQ(env.layout().total_dim(), 11);
  EXPECT_FALSE(env.layout().Find("target_pos").has_value());

  std::vector<float> actions = {0.1f, 2.0f, -3.0f, 0.0f,  // clamped to [-1, 1]
                                0.0f, 0.0f, 0.0f,  0.0f,  //
                                0.5f, 0.5f, 0.5f,  0.5f};
  env.Step(actions);
  const runtime::ObsBatch& obs = env.observables();
  EXPECT_FLOAT_EQ(obs.Component(0, 0)[0], 0.1f);
  EXPECT_EQ(obs.Component(0, 1)[0], 1.0);
  EXPECT_EQ(obs.Component(0, 2)[0], -1.0);
  EXPECT_EQ(obs.Component(0, 3)[2], 0.5);
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) EXPECT_EQ(obs.Component(1, k)[i], env.pos()[i * 3 + k]);
    for (int k = 0; k < 4; ++k) EXPECT_EQ(obs.Component(2, k)[i], env.quat()[i * 4 + k]);
  }
}

TEST(QuadcopterEnvTest, PolicyObservationLayout) {
  QuadcopterEnv env(QuadcopterModel{}, HoveringConfig(), {.num_envs = 2});
  env.Reset(9);
  EXPECT_EQ(env.obs_dim(), 18);
  std::span<const float> o = env.policy_obs().subspan(env.obs_dim(), env.obs_dim());  // env 1
  for (int k = 0; k < 3; ++k) {
    EXPECT_FLOAT_EQ(o[k], static_cast<float>(env.target_pos()[3 + k] - env.pos()[3 + k]));
  }
  // level at reset: the rotation columns are the world axes
  const float identity[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (int k = 0; k < 9; ++k) EXPECT_EQ(o[3 + k], identity[k]);

  QuadcopterEnv vel(QuadcopterModel{}, VelocityTrackingConfig(), {});
  EXPECT_EQ(vel.obs_dim(), 19);
  EXPECT_FLOAT_EQ(vel.policy_obs()[0], static_cast<float>(vel.target_vel()[0]));
  EXPECT_FLOAT_EQ(vel.policy_obs()[18], 0.0f);  // at the hover height
}

// A hand-made spec, independent of the task files.
tasks::TaskSpec HandMadeSpec() {
  tasks::TaskSpec spec;
  spec.id = "quadcopter/test";
  spec.robot = "quadcopter";
  for (const char* name : {"copter_pos", "target_pos"}) {
    tasks::Observable obs;
    obs.name = name;
    obs.dim = 3;
    spec.observables.push_back(obs);
  }
  spec.env["control_hz"] = 50.0;
  spec.env["episode_seconds"] = 4.0;
  spec.env["start_pos"] = std::vector<double>{0.5, 0.0, 1.5};
  spec.env["target_x"] = std::vector<double>{1.0, 2.0};
  spec.env["wind_region_x"] = std::vector<double>{0.2, 0.6};
  spec.env["wind_force"] = std::vector<double>{0.1, 0.0, 0.0};
  return spec;
}

TEST(QuadcopterConfigTest, ReadsTheEnvSection) {
  std::vector<std::string> errors;
  const QuadcopterTaskConfig config = ConfigFromSpec(HandMadeSpec(), &errors);
  EXPECT_TRUE(errors.empty());
  EXPECT_EQ(config.goal, QuadcopterGoal::kReachTarget);
  EXPECT_EQ(config.max_episode_steps(), 200);
  EXPECT_EQ(config.control_dt(), 0.02);
  EXPECT_EQ(config.start_pos[2], 1.5);
  EXPECT_EQ(config.target_x.lo, 1.0);
  EXPECT_EQ(config.target_y.hi, 2.0);  // default kept
  EXPECT_EQ(config.wind_region_x.hi, 0.6);
  EXPECT_EQ(config.wind_force[0], 0.1);
  EXPECT_EQ(config.observables, (std::vector<std::string>{"copter_pos", "target_pos"}));
}

TEST(QuadcopterConfigTest, ReportsBadValues) {
  tasks::TaskSpec spec = HandMadeSpec();
  spec.env["start_pos"] = std::vector<double>{1.0, 2.0};
  spec.env["control_hz"] = std::string("fast");
  spec.env["wind_strength"] = 0.1;
  tasks::Observable unknown;
  unknown.name = "ball_pos";
  spec.observables.push_back(unknown);
  std::vector<std::string> errors;
  const QuadcopterTaskConfig config = ConfigFromSpec(spec, &errors);
  ASSERT_EQ(errors.size(), 4u);
  EXPECT_EQ(errors[0], "the quadcopter env has no setting `wind_strength`");
  EXPECT_EQ(config.control_hz, 100.0);
  EXPECT_EQ(config.start_pos[2], 1.0);
  EXPECT_EQ(MakeQuadcopterEnv(spec, {}, nullptr), nullptr);
}

TEST(QuadcopterConfigTest, VelocityKeysMakeAVelocityTask) {
  tasks::TaskSpec spec = HandMadeSpec();
  spec.env["target_vx"] = std::vector<double>{0.5, 1.0};
  const QuadcopterTaskConfig config = ConfigFromSpec(spec);
  EXPECT_EQ(config.goal, QuadcopterGoal::kTrackVelocity);
  EXPECT_EQ(config.target_vel_x.hi, 1.0);
  EXPECT_EQ(config.target_z.lo, 1.0);  // the hover height
}

// Model constants a task may change, for studies of the physics; the rest
// stays as given.
TEST(QuadcopterConfigTest, ModelConstantsComeFromTheEnvSection) {
  tasks::TaskSpec spec = HandMadeSpec();
  spec.env["linear_drag"] = 0.05;
  spec.env["yaw_torque_per_thrust"] = 0.0251;
  spec.env["inertia"] = std::vector<double>{2e-5, 2e-5, 3e-5};
  spec.env["thrust_frame"] = std::string("transposed");
  spec.env["actions_observable"] = std::string("raw");
  std::vector<std::string> errors;
  EXPECT_TRUE(ConfigFromSpec(spec, &errors).observables.size() == 2 && errors.empty());
  EXPECT_TRUE(ConfigFromSpec(spec).raw_actions_observable);
  const QuadcopterModel model = ModelFromSpec(spec, QuadcopterModel{}, &errors);
  EXPECT_TRUE(errors.empty()) << (errors.empty() ? "" : errors[0]);
  EXPECT_EQ(model.linear_drag, 0.05);
  EXPECT_EQ(model.yaw_torque_per_thrust, 0.0251);
  EXPECT_EQ(model.inertia_zz, 3e-5);
  EXPECT_EQ(model.mass, QuadcopterModel{}.mass);
  EXPECT_EQ(model.thrust_frame, ThrustFrame::kTransposedR);
  // without yaw drag (the default) the mixer asks for no yaw torque instead
  // of dividing by zero
  const QuadcopterModel upstream;
  ASSERT_EQ(upstream.yaw_torque_per_thrust, 0.0);
  double thrust[4];
  const double torque[3] = {0.0, 0.0, 1e-3};
  MixInverse(upstream, 0.3, torque, thrust);
  for (double f : thrust) EXPECT_DOUBLE_EQ(f, 0.075);

  spec.env["mass"] = -1.0;
  spec.env["angular_drag"] = -2.0;
  spec.env["thrust_frame"] = std::string("rows");
  errors.clear();
  const QuadcopterModel bad = ModelFromSpec(spec, QuadcopterModel{}, &errors);
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_EQ(errors[0], "env key `mass` must be positive");
  EXPECT_EQ(errors[1], "env key `angular_drag` must be zero or positive");
  EXPECT_EQ(errors[2], "env key `thrust_frame` must be \"body_z\" or \"transposed\"");
  EXPECT_EQ(bad.thrust_frame, ThrustFrame::kBodyZ);
  EXPECT_EQ(bad.mass, QuadcopterModel{}.mass);
  EXPECT_EQ(MakeQuadcopterEnv(spec, {}, nullptr), nullptr);
}

// policy_target = "absolute": the target and the copter's position side by
// side instead of their difference.
TEST(QuadcopterConfigTest, AbsoluteTargetObservation) {
  tasks::TaskSpec spec = HandMadeSpec();
  spec.env["policy_target"] = std::string("absolute");
  std::vector<std::string> errors;
  auto env = MakeQuadcopterEnv(spec, {.num_envs = 2}, &errors);
  ASSERT_NE(env, nullptr) << errors[0];
  ASSERT_EQ(env->obs_dim(), 21);
  env->Reset(3);
  const auto obs = env->policy_obs();
  for (int e = 0; e < 2; ++e) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_FLOAT_EQ(obs[e * 21 + k], static_cast<float>(env->target_pos()[e * 3 + k]));
      EXPECT_FLOAT_EQ(obs[e * 21 + 18 + k], static_cast<float>(env->pos()[e * 3 + k]));
    }
  }
  spec.env["target_vx"] = std::vector<double>{0.5, 1.0};
  EXPECT_EQ(MakeQuadcopterEnv(spec, {}, nullptr)->obs_dim(), 20);
  spec.env["policy_target"] = std::string("sideways");
  errors.clear();
  EXPECT_EQ(MakeQuadcopterEnv(spec, {}, &errors), nullptr);
  ASSERT_FALSE(errors.empty());
  EXPECT_EQ(errors.back(), "env key `policy_target` must be \"relative\" or \"absolute\"");
}

// The shipped task files, through the loader.
TEST(QuadcopterConfigTest, ShippedTasksMatchTheBuiltInConfigs) {
  struct Case {
    const char* id;
    QuadcopterTaskConfig expected;
  };
  for (const Case& c : {Case{"quadcopter/hovering", HoveringConfig()},
                        Case{"quadcopter/wind_field", WindFieldConfig()},
                        Case{"quadcopter/velocity_tracking", VelocityTrackingConfig()}}) {
    SCOPED_TRACE(c.id);
    const tasks::LoadResult loaded = tasks::LoadTask(c.id);
    ASSERT_TRUE(loaded.spec.has_value()) << loaded.errors.size() << " errors";
    std::vector<std::string> errors;
    const QuadcopterTaskConfig config = ConfigFromSpec(*loaded.spec, &errors);
    EXPECT_TRUE(errors.empty()) << (errors.empty() ? "" : errors[0]);
    const QuadcopterTaskConfig& e = c.expected;
    EXPECT_EQ(config.goal, e.goal);
    EXPECT_EQ(config.max_episode_steps(), e.max_episode_steps());
    EXPECT_EQ(config.start_pos, e.start_pos);
    for (auto [got, want] : {std::pair{config.target_x, e.target_x},
                             {config.target_y, e.target_y},
                             {config.target_z, e.target_z},
                             {config.target_vel_x, e.target_vel_x},
                             {config.target_vel_y, e.target_vel_y},
                             {config.target_vel_z, e.target_vel_z},
                             {config.wind_region_x, e.wind_region_x}}) {
      EXPECT_EQ(got.lo, want.lo);
      EXPECT_EQ(got.hi, want.hi);
    }
    EXPECT_EQ(config.wind_force, e.wind_force);
    EXPECT_EQ(config.safe_box_min, e.safe_box_min);
    EXPECT_EQ(config.safe_box_max, e.safe_box_max);
    std::vector<std::string> sorted_got = config.observables;
    std::vector<std::string> sorted_want = e.observables;
    std::sort(sorted_got.begin(), sorted_got.end());
    std::sort(sorted_want.begin(), sorted_want.end());
    EXPECT_EQ(sorted_got, sorted_want);
    EXPECT_NE(MakeQuadcopterEnv(*loaded.spec, {}, nullptr), nullptr);
  }
}

}  // namespace
}  // namespace rewardc::sim
