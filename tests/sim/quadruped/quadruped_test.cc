// Behaviour of the quadruped model, env and scripted controllers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "base/rng.h"
#include "sim/ode.h"
#include "sim/quadruped/quadruped.h"
#include "sim/quadruped/quadruped_controllers.h"
#include "sim/quadruped/quadruped_env.h"
#include "sim/task_env.h"
#include "tasks/task_spec.h"

namespace rewardc::sim::quadruped {
namespace {

std::array<double, kNumJoints> DefaultAngles(const QuadrupedModel& model) {
  std::array<double, kNumJoints> a;
  for (int j = 0; j < kNumJoints; ++j) a[j] = model.DefaultAngle(j);
  return a;
}

tasks::TaskSpec LoadShipped(const std::string& id) {
  tasks::LoadResult r = tasks::LoadTask(id);
  EXPECT_TRUE(r.spec.has_value()) << id;
  return r.spec.value_or(tasks::TaskSpec{});
}

TEST(QuadrupedModelTest, MassesAndPoseFollowTheUpstreamRobot) {
  const QuadrupedModel model;
  // the URDF's links lumped per body: 27.66 kg base, 6.34 kg per leg
  EXPECT_NEAR(model.TotalMass(), 53.02, 0.01);
  // default pose [OIGE]: HAA +-0.03 outwards, HFE 0.4 / -0.4, KFE -0.8 / 0.8
  EXPECT_DOUBLE_EQ(model.DefaultAngle(JointIndex(kHaa, kLF)), 0.03);
  EXPECT_DOUBLE_EQ(model.DefaultAngle(JointIndex(kHaa, kRH)), -0.03);
  EXPECT_DOUBLE_EQ(model.DefaultAngle(JointIndex(kHfe, kRF)), 0.4);
  EXPECT_DOUBLE_EQ(model.DefaultAngle(JointIndex(kHfe, kLH)), -0.4);
  EXPECT_DOUBLE_EQ(model.DefaultAngle(JointIndex(kKfe, kLF)), -0.8);
  EXPECT_DOUBLE_EQ(model.DefaultAngle(JointIndex(kKfe, kRH)), 0.8);
  // the HAA ranges of [MJ]: left -0.72..0.49, right -0.49..0.72
  EXPECT_EQ(model.Limits(JointIndex(kHaa, kLH)), (std::array<double, 2>{-0.72, 0.49}));
  EXPECT_EQ(model.Limits(JointIndex(kHaa, kRF)), (std::array<double, 2>{-0.49, 0.72}));
  for (int j = 0; j < kNumJoints; ++j) {
    const auto limits = model.Limits(j);
    EXPECT_LT(limits[0], model.DefaultAngle(j)) << kJointNames[j];
    EXPECT_GT(limits[1], model.DefaultAngle(j)) << kJointNames[j];
    // ODE's stops work only inside (-pi, pi)
    EXPECT_GT(limits[0], -M_PI);
    EXPECT_LT(limits[1], M_PI);
  }
  // the feet of the default pose lie 0.54 m below the base, in front of and
  // behind the hips, mirrored between the legs
  const auto angles = DefaultAngles(model);
  EXPECT_NEAR(StandingHeight(model, angles.data()), 0.5427, 0.0005);
  const LegPoints lf = LegKinematics(model, kLF, angles.data());
  const LegPoints rh = LegKinematics(model, kRH, angles.data());
  EXPECT_GT(lf.foot_centre[0], lf.hfe[0]);
  EXPECT_NEAR(lf.foot_centre[0], -rh.foot_centre[0], 1e-12);
  EXPECT_NEAR(lf.foot_centre[1], -rh.foot_centre[1], 1e-12);
  EXPECT_NEAR(lf.foot_centre[2], rh.foot_centre[2], 1e-12);
}

TEST(QuadrupedEnvTest, SetStateRoundTripsThroughOde) {
  const QuadrupedModel model;
  QuadrupedEnv env(model, RunningConfig(), {});
  std::array<double, kNumJoints> q, qd;
  base::Rng rng(3);
  for (int j = 0; j < kNumJoints; ++j) {
    const auto limits = model.Limits(j);
    q[j] = rng.Uniform(limits[0] + 0.1, limits[1] - 0.1);
    qd[j] = rng.Uniform(-2.0, 2.0);
  }
  const double half = 0.3;  // a yaw of 0.6 rad
  env.SetState(0, {0.5, -0.2, 1.5}, {std::cos(half), 0, 0, std::sin(half)}, {0.3, 0.1, -0.2},
               {0.0, 0.0, 0.4}, q, qd);
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_NEAR(env.joint_pos()[j], q[j], 1e-9) << kJointNames[j];
    EXPECT_NEAR(env.joint_vel()[j], qd[j], 1e-9) << kJointNames[j];
  }
  EXPECT_NEAR(env.pos()[0], 0.5, 1e-12);
  EXPECT_NEAR(env.pos()[2], 1.5, 1e-12);
  EXPECT_NEAR(env.linvel()[0], 0.3, 1e-12);
  EXPECT_NEAR(env.angvel()[2], 0.4, 1e-12);
  EXPECT_NEAR(env.JointSeparation(0), 0.0, 1e-9);
  // the feet where the kinematics put them: base at the origin, no rotation
  env.SetState(0, {0, 0, 1.0}, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0}, q, qd);
  for (int leg = 0; leg < kNumLegs; ++leg) {
    const LegPoints p = LegKinematics(model, leg, q.data());
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(env.foot_pos()[leg * 3 + k], p.foot_centre[k] + (k == 2 ? 1.0 : 0.0), 1e-9);
    }
  }
}

// Positive angles turn the way the frames say: HFE > 0 swings the foot back.
TEST(QuadrupedEnvTest, JointSignsMatchTheFrames) {
  const QuadrupedModel model;
  std::array<double, kNumJoints> q{};
  const LegPoints zero = LegKinematics(model, kLF, q.data());
  q[JointIndex(kHfe, kLF)] = 0.3;
  EXPECT_LT(LegKinematics(model, kLF, q.data()).foot_centre[0], zero.foot_centre[0]);
  q = {};
  q[JointIndex(kHaa, kLF)] = 0.3;
  EXPECT_GT(LegKinematics(model, kLF, q.data()).foot_centre[1], zero.foot_centre[1]);
}

TEST(QuadrupedEnvTest, ResetStandsInTheDefaultPoseAndObservesIt) {
  for (const QuadrupedTaskConfig& config :
       {VelocityTrackingConfig(), RunningConfig(), WalkingToTargetConfig()}) {
    QuadrupedEnv env(QuadrupedModel{}, config, {.num_envs = 4});
    env.Reset(5);
    for (int i = 0; i < env.num_envs(); ++i) {
      const float* o = &env.policy_obs()[i * kObsDim];
      EXPECT_FLOAT_EQ(o[6], 0.0f);  // gravity straight down in the base frame
      EXPECT_FLOAT_EQ(o[8], -1.0f);
      for (int j = 0; j < kNumJoints; ++j) {
        EXPECT_NEAR(o[12 + j], 0.0f, 1e-6);                              // at the default angles
        EXPECT_LE(std::abs(o[24 + j]), 0.1 * kJointVelObsScale + 1e-7);  // jittered velocities
        EXPECT_EQ(o[36 + j], 0.0f);                                      // no action yet
      }
      const double* tp = &env.target_pos()[i * 3];
      const double* tv = &env.target_vel()[i * 3];
      switch (config.goal) {
        case QuadrupedGoal::kTrackVelocity:
          EXPECT_GE(tv[0], 0.5);
          EXPECT_LE(tv[0], 1.5);
          EXPECT_FLOAT_EQ(o[9], static_cast<float>(tv[0] * kLinVelObsScale));
          break;
        case QuadrupedGoal::kRunForward:
          EXPECT_FLOAT_EQ(o[9], 1.0f);
          EXPECT_FLOAT_EQ(o[10], 0.0f);
          break;
        case QuadrupedGoal::kReachTarget:
          EXPECT_GE(tp[0], 1.0);
          EXPECT_LE(tp[0], 3.0);
          EXPECT_NEAR(o[9], tp[0], 1e-6);
          EXPECT_NEAR(o[10], tp[1], 1e-6);
          EXPECT_NEAR(o[11], std::hypot(tp[0], tp[1]), 1e-6);
          break;
      }
    }
  }
}

// The scripted stand keeps every robot's base above 0.5 m for the whole
// episode on every shipped task, and the episodes run to the time-out.
TEST(QuadrupedControllerTest, StandHoldsTheBaseUpOnEveryTask) {
  for (const char* id :
       {"quadruped/velocity_tracking", "quadruped/running", "quadruped/walking_to_target"}) {
    SCOPED_TRACE(id);
    std::vector<std::string> errors;
    auto env = MakeQuadrupedEnv(LoadShipped(id), {.num_envs = 8, .num_threads = 2}, &errors);
    ASSERT_NE(env, nullptr) << (errors.empty() ? "" : errors[0]);
    env->Reset(11);
    std::vector<float> actions(env->num_envs() * kActDim);
    double lowest = 1.0;
    for (int step = 1; step <= env->max_episode_steps(); ++step) {
      ASSERT_TRUE(env->ScriptedActions("scripted:stand", actions));
      env->Step(actions);
      for (int i = 0; i < env->num_envs(); ++i) {
        ASSERT_EQ(env->terminated()[i], 0) << "env " << i << " at step " << step;
        lowest = std::min(lowest, env->pos()[i * 3 + 2]);
        if (step == env->max_episode_steps()) {
          EXPECT_EQ(env->truncated()[i], 1);
        }
      }
    }
    EXPECT_GT(lowest, 0.52);
    // standing still: no drift of the base
    for (int i = 0; i < env->num_envs(); ++i) {
      EXPECT_LT(std::hypot(env->pos()[i * 3], env->pos()[i * 3 + 1]), 0.01);
    }
  }
}

TEST(QuadrupedControllerTest, LimpRobotFallsAndTheEpisodeEnds) {
  QuadrupedEnv env(QuadrupedModel{}, RunningConfig(), {.num_envs = 4});
  env.Reset(2);
  std::vector<float> actions(env.num_envs() * kActDim);
  std::vector<int> ended_at(env.num_envs(), 0);
  for (int step = 1; step <= 2 * 60; ++step) {
    ZeroPolicy(env, actions);
    env.Step(actions);
    for (int i = 0; i < env.num_envs(); ++i) {
      if (ended_at[i] == 0 && env.terminated()[i]) {
        ended_at[i] = step;
        // the base lies on the ground
        EXPECT_LT(env.pos()[i * 3 + 2], 0.2);
      }
    }
    env.ResetDone();
  }
  for (int i = 0; i < env.num_envs(); ++i) {
    EXPECT_GT(ended_at[i], 0) << "env " << i << " never fell";
    EXPECT_LT(ended_at[i], 60) << "env " << i << " took more than a second to fall";
  }
}

TEST(QuadrupedControllerTest, NamesAreRegistered) {
  QuadrupedEnv env(QuadrupedModel{}, RunningConfig(), {});
  EXPECT_EQ(env.ScriptedPolicyNames(),
            (std::vector<std::string>{"scripted:stand", "scripted:zero"}));
  std::vector<float> actions(kActDim, 7.0f);
  EXPECT_FALSE(env.ScriptedActions("scripted:hover", actions));
  EXPECT_EQ(actions[0], 7.0f);
}

// Extreme commands, collapses and flailing: every joint stays within its
// limits. ODE switches a stop on once the joint has passed it, so a joint
// that slams into a stop overshoots by at most one physics step's travel at
// the speed limit; at rest against a stop it sits on the stop.
TEST(QuadrupedEnvTest, JointLimitsHold) {
  const QuadrupedModel model;
  QuadrupedTaskConfig config = RunningConfig();
  config.action_scale = 3.0;  // targets far beyond every limit
  QuadrupedEnv env(model, config, {.num_envs = 3});
  env.Reset(4);
  const double one_step_travel = model.velocity_limit * env.physics_dt();
  std::vector<float> actions(env.num_envs() * kActDim);
  double worst = 0.0, worst_at_rest = 0.0;
  for (int step = 0; step < 3 * 60; ++step) {
    for (int j = 0; j < kActDim; ++j) {
      actions[j] = 1.0f;                                              // env 0: all up
      actions[kActDim + j] = -1.0f;                                   // env 1: all down
      actions[2 * kActDim + j] = (step / 15 + j) % 2 ? 1.0f : -1.0f;  // env 2: flailing
    }
    env.Step(actions);
    for (int i = 0; i < env.num_envs(); ++i) {
      for (int j = 0; j < kNumJoints; ++j) {
        const auto limits = model.Limits(j);
        const double q = env.joint_pos()[i * kNumJoints + j];
        const double past = std::max(limits[0] - q, q - limits[1]);
        worst = std::max(worst, past);
        if (std::abs(env.joint_vel()[i * kNumJoints + j]) < 0.5) {
          worst_at_rest = std::max(worst_at_rest, past);
        }
        // the targets themselves are clamped to the limits
        const double target = env.joint_target()[i * kNumJoints + j];
        EXPECT_GE(target, limits[0]);
        EXPECT_LE(target, limits[1]);
      }
    }
    env.ResetDone();
  }
  EXPECT_LT(worst, one_step_travel) << "rad past a stop";
  EXPECT_LT(worst_at_rest, 0.01) << "rad past a stop, at rest";
}

// The same seed gives the same trajectories on one thread and on two.
TEST(QuadrupedEnvTest, SameSeedSameTraceOnOneAndTwoThreads) {
  auto trace = [](int threads) {
    QuadrupedEnv env(QuadrupedModel{}, WalkingToTargetConfig(),
                     {.num_envs = 6, .num_threads = threads});
    env.Reset(21);
    base::Rng rng(8);
    std::vector<float> actions(env.num_envs() * kActDim);
    std::vector<double> out;
    for (int step = 0; step < 120; ++step) {
      for (float& a : actions) a = static_cast<float>(rng.Uniform(-1.0, 1.0));
      env.Step(actions);
      out.insert(out.end(), env.pos().begin(), env.pos().end());
      out.insert(out.end(), env.joint_pos().begin(), env.joint_pos().end());
      out.insert(out.end(), env.policy_obs().begin(), env.policy_obs().end());
      env.ResetDone();
    }
    return out;
  };
  const std::vector<double> one = trace(1);
  const std::vector<double> two = trace(2);
  ASSERT_EQ(one.size(), two.size());
  EXPECT_TRUE(one == two) << "traces differ between 1 and 2 threads";
}

TEST(QuadrupedEnvTest, OffsetAndIncrementalActions) {
  const QuadrupedModel model;
  QuadrupedTaskConfig config = RunningConfig();
  QuadrupedEnv offset(model, config, {});
  std::vector<float> half(kActDim, 0.5f);
  offset.Step(half);
  offset.Step(half);
  const int knee = JointIndex(kKfe, kLF);
  EXPECT_NEAR(offset.joint_target()[knee], model.DefaultAngle(knee) + 0.25, 1e-12);
  config.action_mode = ActionMode::kIncremental;
  config.action_scale = 13.5 / 60.0;  // upstream
  QuadrupedEnv incremental(model, config, {});
  incremental.Step(half);
  incremental.Step(half);
  EXPECT_NEAR(incremental.joint_target()[knee], model.DefaultAngle(knee) + 13.5 / 60.0, 1e-12);
  // NaN holds the default (offsets) and never reaches the simulation
  std::vector<float> nan(kActDim, std::nanf(""));
  offset.Step(nan);
  EXPECT_NEAR(offset.joint_target()[knee], model.DefaultAngle(knee), 1e-12);
  EXPECT_TRUE(std::isfinite(offset.pos()[2]));
}

// The motor-row PD law of ApplyImplicitPd, on a single link held out
// horizontally from a hinge on the static world: it settles where the drive
// torque kp (q* - q) carries the link's weight, m g l.
TEST(QuadrupedDriveTest, ImplicitPdSettlesWithTheSagOfAStiffness) {
  EnsureOdeThreadData();
  for (bool implicit : {true, false}) {
    SCOPED_TRACE(implicit ? "implicit" : "explicit");
    OdeWorld world;
    dWorldSetGravity(world.id(), 0, 0, -9.81);
    const double m = 2.0, l = 0.3, kp = 300.0, kd = 6.0;
    dBodyID link = dBodyCreate(world.id());
    dMass mass;
    dMassSetSphereTotal(&mass, m, 0.02);
    dBodySetMass(link, &mass);
    dBodySetPosition(link, l, 0, 1);
    dJointID hinge = dJointCreateHinge(world.id(), nullptr);
    dJointAttach(hinge, link, nullptr);
    dJointSetHingeAnchor(hinge, 0, 0, 1);
    dJointSetHingeAxis(hinge, 0, 1, 0);  // gravity turns the link about +y
    const double h = 1.0 / 120.0;
    for (int step = 0; step < 600; ++step) {
      const double q = dJointGetHingeAngle(hinge);
      const double qd = dJointGetHingeAngleRate(hinge);
      if (implicit) {
        ApplyImplicitPd(hinge, 0.0, q, qd, kp, kd, 80.0, 20.0);
      } else {
        // explicit needs a finer step than the implicit law (the bench says why)
        ApplyExplicitPd(hinge, 0.0, q, qd, kp, kd, 80.0, 20.0);
      }
      dWorldStep(world.id(), implicit ? h : h / 4);
    }
    const double sag = dJointGetHingeAngle(hinge);
    // small angle: m g l cos(q) = kp (-q) ... about 0.0196 rad
    EXPECT_NEAR(sag, m * 9.81 * l * std::cos(sag) / kp, 2e-4);
    EXPECT_NEAR(dJointGetHingeAngleRate(hinge), 0.0, 1e-6);
  }
}

// A drive law that rings (explicit PD at too long a step) ends the episode
// instead of crashing ODE.
TEST(QuadrupedEnvTest, ADivergingSimulationEndsTheEpisode) {
  QuadrupedModel model;
  model.drive_mode = DriveMode::kExplicitPd;
  model.gravity = 0.0;
  QuadrupedTaskConfig config = RunningConfig();
  config.physics_substeps = 1;
  config.start_pos[2] = 50.0;
  QuadrupedEnv env(model, config, {});
  std::vector<float> jump(kActDim, 0.6f);
  bool ended = false;
  for (int step = 0; step < 120 && !ended; ++step) {
    env.Step(jump);
    ended = env.terminated()[0] != 0;
  }
  EXPECT_TRUE(ended);
  env.ResetDone();
  EXPECT_TRUE(std::isfinite(env.pos()[2]));
  EXPECT_NEAR(env.pos()[2], 50.0, 1e-9);
}

TEST(QuadrupedConfigTest, ShippedTasksBuildTheirEnvs) {
  struct Expect {
    const char* id;
    QuadrupedGoal goal;
  };
  for (const Expect& e : {Expect{"quadruped/velocity_tracking", QuadrupedGoal::kTrackVelocity},
                          Expect{"quadruped/running", QuadrupedGoal::kRunForward},
                          Expect{"quadruped/walking_to_target", QuadrupedGoal::kReachTarget}}) {
    SCOPED_TRACE(e.id);
    const tasks::TaskSpec spec = LoadShipped(e.id);
    std::vector<std::string> errors;
    const QuadrupedTaskConfig config = ConfigFromSpec(spec, &errors);
    EXPECT_TRUE(errors.empty()) << errors[0];
    EXPECT_EQ(config.goal, e.goal);
    EXPECT_EQ(config.max_episode_steps(), 300);
    EXPECT_EQ(config.observables.size(), spec.observables.size());
    auto made = MakeTaskEnv(spec, 2, 1);
    ASSERT_TRUE(made) << made.error();
    const auto& env = *made;
    EXPECT_EQ(env->obs_dim(), kObsDim);
    EXPECT_EQ(env->act_dim(), kActDim);
    EXPECT_DOUBLE_EQ(env->control_dt(), 1.0 / 60.0);
  }
}

TEST(QuadrupedConfigTest, MisfittingSettingsAreReported) {
  tasks::TaskSpec spec = LoadShipped("quadruped/running");
  spec.env["wind_force"] = std::vector<double>{1.0, 0.0, 0.0};  // a quadcopter key
  spec.env["start_pos"] = std::vector<double>{0.0, 0.0, 0.3};   // feet in the ground
  spec.env["action_scale"] = -1.0;
  spec.env["action_increments"] = 2.0;
  spec.env["episode_seconds"] = std::string("five");
  spec.env["control_hz"] = 1e-9;                   // a control step of 30 years
  spec.env["start_joint_velocity_noise"] = 1e300;  // beyond any drive
  spec.env["target_x"] = std::vector<double>{-INFINITY, INFINITY};
  spec.env["safe_box_min"] = std::vector<double>{-INFINITY, NAN, 0.5};
  tasks::Observable extra;
  extra.name = "copter_pos";
  spec.observables.push_back(extra);
  auto made = MakeTaskEnv(spec, 1, 1);
  ASSERT_FALSE(made);
  const std::string error = made.error();
  for (const char* part :
       {"does not fit the quadruped", "no setting `wind_force`", "`start_pos`", "standing robot",
        "`action_scale` must be positive", "`action_increments`", "`episode_seconds` must be",
        "`control_hz` must be between 1 and 1000", "`start_joint_velocity_noise` must be between",
        "`target_x` must be between", "`safe_box_min` and `safe_box_max` must give min < max",
        "no observable `copter_pos`"}) {
    EXPECT_NE(error.find(part), std::string::npos) << part << "\n" << error;
  }
}

// The physics step is the task's: physics_substeps steps per control step,
// a whole number, none longer than kMaxPhysicsStep.
TEST(QuadrupedConfigTest, ThePhysicsStepIsATaskSetting) {
  tasks::TaskSpec spec = LoadShipped("quadruped/running");
  for (double substeps : {1.0, 2.0, 4.0}) {
    spec.env["physics_substeps"] = substeps;
    std::vector<std::string> errors;
    const QuadrupedTaskConfig config = ConfigFromSpec(spec, &errors);
    EXPECT_TRUE(errors.empty()) << errors[0];
    EXPECT_EQ(config.physics_substeps, static_cast<int>(substeps));
    auto made = MakeTaskEnv(spec, 1, 1);
    ASSERT_TRUE(made) << made.error();
    const auto* env = dynamic_cast<const QuadrupedEnv*>(made->get());
    ASSERT_NE(env, nullptr);
    EXPECT_EQ(env->substeps(), static_cast<int>(substeps));
    EXPECT_DOUBLE_EQ(env->physics_dt(), 1.0 / (60.0 * substeps));
  }
  for (const auto& [value, part] :
       {std::pair{tasks::Value{1.5}, "`physics_substeps` must be a whole number from 1 to 64"},
        {tasks::Value{0.0}, "`physics_substeps` must be a whole number from 1 to 64"},
        {tasks::Value{65.0}, "`physics_substeps` must be a whole number from 1 to 64"},
        {tasks::Value{std::string("two")}, "`physics_substeps` must be a whole number"}}) {
    spec.env["physics_substeps"] = value;
    auto made = MakeTaskEnv(spec, 1, 1);
    ASSERT_FALSE(made) << part;
    EXPECT_NE(made.error().find(part), std::string::npos) << made.error();
  }
  // one physics step per control step at 30 Hz would be 1/30 s
  spec.env["physics_substeps"] = 1.0;
  spec.env["control_hz"] = 30.0;
  spec.env["episode_seconds"] = 1.0;
  auto made = MakeTaskEnv(spec, 1, 1);
  ASSERT_FALSE(made);
  EXPECT_NE(made.error().find("physics step of 0.03333 s: it must be at most 1/60 s"),
            std::string::npos)
      << made.error();
  EXPECT_NE(made.error().find("raise `physics_substeps` to at least 2"), std::string::npos)
      << made.error();
  spec.env["physics_substeps"] = 2.0;
  EXPECT_TRUE(MakeTaskEnv(spec, 1, 1));
}

// Speculative foot contacts: a foot that will reach the ground within the
// physics step stops at the surface instead of sinking by the step's travel,
// and a contact that the foot does not reach applies no force at all (normal
// or friction): the robot moves exactly as without it.
TEST(QuadrupedEnvTest, SpeculativeContactsStopAFootAtTheSurfaceAndLeaveOthersAlone) {
  const QuadrupedModel model;
  const std::array<double, kNumJoints> angles = DefaultAngles(model);
  const std::array<double, kNumJoints> still{};
  const double standing = StandingHeight(model, angles.data());
  // One control step of one physics step (1/60 s) from a level robot whose
  // lowest feet are `gap` above the ground, moving at `v` (world frame).
  // Returns the lowest foot's bottom (m) and the state after the step.
  struct After {
    double lowest_foot = 0.0;
    std::vector<double> state;
  };
  auto step = [&](bool speculative, double gap, const std::array<double, 3>& v) {
    QuadrupedTaskConfig config = RunningConfig();
    config.physics_substeps = 1;
    config.speculative_contacts = speculative;
    QuadrupedEnv env(model, config, {});
    env.SetState(0, {0.0, 0.0, standing + gap}, {1, 0, 0, 0}, v, {0, 0, 0}, angles, still);
    std::vector<float> zero(kActDim, 0.0f);
    env.Step(zero);
    After after;
    after.lowest_foot = 1.0;
    for (int leg = 0; leg < kNumLegs; ++leg) {
      after.lowest_foot =
          std::min(after.lowest_foot, env.foot_pos()[leg * 3 + 2] - model.foot_radius);
    }
    for (auto values : {env.pos(), env.linvel(), env.angvel(), env.joint_pos(), env.joint_vel()}) {
      after.state.insert(after.state.end(), values.begin(), values.end());
    }
    return after;
  };

  // landing at 3 m/s from 1 cm: a step's travel is 5 cm
  const After sinks = step(false, 0.01, {0.5, 0.0, -3.0});
  const After stops = step(true, 0.01, {0.5, 0.0, -3.0});
  EXPECT_LT(sinks.lowest_foot, -0.03) << "without it the feet sink by the step's travel";
  EXPECT_GT(stops.lowest_foot, -0.005) << "the speculative contact stops the feet at the surface";

  // passing 3 cm above the ground at 1 m/s down and 1 m/s forward: within
  // the margin, so the contacts exist, but the feet close only 1.7 cm
  const After plain = step(false, 0.03, {1.0, 0.0, -1.0});
  const After spec = step(true, 0.03, {1.0, 0.0, -1.0});
  EXPECT_GT(spec.lowest_foot, 0.005);
  ASSERT_EQ(plain.state.size(), spec.state.size());
  for (size_t k = 0; k < plain.state.size(); ++k) {
    EXPECT_NEAR(plain.state[k], spec.state[k], 1e-9) << "component " << k;
  }
}

TEST(QuadrupedConfigTest, FootContactsAreATaskSetting) {
  tasks::TaskSpec spec = LoadShipped("quadruped/running");
  for (const auto& [word, speculative] :
       {std::pair{"speculative", true}, std::pair{"penetrating", false}}) {
    spec.env["foot_contacts"] = std::string(word);
    std::vector<std::string> errors;
    EXPECT_EQ(ConfigFromSpec(spec, &errors).speculative_contacts, speculative);
    EXPECT_TRUE(errors.empty());
  }
  spec.env["foot_contacts"] = std::string("sticky");
  auto made = MakeTaskEnv(spec, 1, 1);
  ASSERT_FALSE(made);
  EXPECT_NE(made.error().find("`foot_contacts`"), std::string::npos) << made.error();
}

}  // namespace
}  // namespace rewardc::sim::quadruped
