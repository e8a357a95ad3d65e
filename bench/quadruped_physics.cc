// quadruped_physics: how accurately and how fast the ODE quadruped runs at a
// given physics step, solver and drive law; the measurements behind the
// choices in sim/quadruped/quadruped.h (written up in docs/quadruped.md).
//
// Consumes: an optional output path (default quadruped_physics.json).
// Produces: a table on stdout and the same numbers as JSON. Per setting:
//   stand   the drives hold the default pose for 5 s from a drop of 5 mm:
//           lowest and final base height, the largest horizontal slip of a
//           foot after the first second, the deepest foot penetration, the
//           largest gap between the two halves of a joint, the knee angle's
//           sag below its target;
//   flight  the limp robot tumbles for 1 s without gravity or ground (no
//           joint stop reached): drift of its kinetic energy, which should be
//           conserved, relative to its value at the start (without gravity,
//           so that the integrator's first-order error in a free fall,
//           g t h / 2 in height, does not swamp the articulated motion);
//   swing   the robot floats without gravity and every joint target jumps by
//           0.3 rad: the largest overshoot past the new target and the
//           largest joint speed over 0.5 s (an unstable drive law rings or
//           blows up here, where a leg carries no weight);
//   fall    the limp robot collapses onto the ground for 2 s: the largest
//           gain of mechanical energy over the start (contacts and stops
//           should only remove energy);
//   cost    microseconds of CPU time per physics step of a standing robot
//           (one thread; CPU time, so that other work on the machine does not
//           count).
// With a second argument `steps`, only the chosen drive and solver run, at
// physics steps of 1/60, 1/120 and 1/240 s (a task's `physics_substeps` of
// 1, 2 and 4 at 60 Hz).
// With a second argument `cost`, only the chosen setting and the same
// setting without a torque limit run, three times in turn: the motor rows
// are then unbounded, which ODE's direct solver factors with the joints'
// rows instead of pivoting on them one by one, so the pair measures what the
// bounded motor rows cost (a standing robot's torques stay far below the
// limit, so both stand the same).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <time.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "bench/bench_json.h"
#include "sim/quadruped/quadruped.h"
#include "sim/quadruped/quadruped_controllers.h"
#include "sim/quadruped/quadruped_env.h"

namespace {

namespace q = rewardc::sim::quadruped;

struct Setting {
  q::DriveMode drive;
  double physics_hz;
  int iterations;  // 0: dWorldStep
  double kp = q::QuadrupedModel{}.kp;
  double kd = q::QuadrupedModel{}.kd;
  double effort_limit = q::QuadrupedModel{}.effort_limit;  // N m; infinite: unbounded motor rows
};

struct Result {
  Setting s;
  double stand_min_z = 0, stand_final_z = 0, slip = 0, penetration = 0, separation = 0;
  double knee_sag = 0;
  bool stood = true;
  double flight_drift = 0;  // relative to the initial kinetic energy
  double swing_overshoot = 0, swing_max_speed = 0, swing_final_error = 0;
  double fall_gain = 0;  // J
  double us_per_step = 0;
};

double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

std::string DriveName(q::DriveMode d) {
  return d == q::DriveMode::kImplicitMotor ? "implicit" : "explicit";
}

q::QuadrupedModel ModelFor(const Setting& s) {
  q::QuadrupedModel model;
  model.drive_mode = s.drive;
  model.solver_iterations = s.iterations;
  model.kp = s.kp;
  model.kd = s.kd;
  model.effort_limit = s.effort_limit;
  return model;
}

std::array<double, q::kNumJoints> DefaultAngles(const q::QuadrupedModel& m) {
  std::array<double, q::kNumJoints> a;
  for (int j = 0; j < q::kNumJoints; ++j) a[j] = m.DefaultAngle(j);
  return a;
}

Result Measure(const Setting& s) {
  Result r;
  r.s = s;
  const q::QuadrupedModel model = ModelFor(s);
  q::QuadrupedTaskConfig config = q::RunningConfig();
  config.physics_substeps = static_cast<int>(std::lround(s.physics_hz / config.control_hz));
  config.start_joint_velocity_noise = 0.0;
  const std::array<double, q::kNumJoints> angles = DefaultAngles(model);
  config.start_pos[2] = q::StandingHeight(model, angles.data()) + 0.005;
  std::vector<float> actions(q::kActDim, 0.0f);

  // stand
  {
    config.episode_seconds = 5.0;
    q::QuadrupedEnv env(model, config, {});
    env.Reset(1);
    r.stand_min_z = env.pos()[2];
    std::array<double, 12> feet_at_1s{};
    for (int step = 1; step <= env.max_episode_steps(); ++step) {
      q::StandPolicy(env, actions);
      env.Step(actions);
      if (env.terminated()[0]) r.stood = false;
      r.stand_min_z = std::min(r.stand_min_z, env.pos()[2]);
      r.penetration = std::max(r.penetration, env.max_penetration()[0]);
      r.separation = std::max(r.separation, env.JointSeparation(0));
      if (step == static_cast<int>(config.control_hz)) {
        std::copy_n(env.foot_pos().begin(), 12, feet_at_1s.begin());
      }
      if (step > static_cast<int>(config.control_hz)) {
        for (int leg = 0; leg < q::kNumLegs; ++leg) {
          const double dx = env.foot_pos()[leg * 3] - feet_at_1s[leg * 3];
          const double dy = env.foot_pos()[leg * 3 + 1] - feet_at_1s[leg * 3 + 1];
          r.slip = std::max(r.slip, std::sqrt(dx * dx + dy * dy));
        }
      }
      if (env.terminated()[0] || env.truncated()[0]) break;
    }
    r.stand_final_z = env.pos()[2];
    // knee sag of the front left leg: target minus angle (KFE bends negative)
    const int knee = q::JointIndex(q::kKfe, q::kLF);
    r.knee_sag = env.joint_pos()[knee] - env.joint_target()[knee];
  }
  // flight: limp, tumbling, no gravity, far above the ground
  {
    q::QuadrupedModel weightless = model;
    weightless.gravity = 0.0;
    config.episode_seconds = 1.0;
    config.start_pos[2] = 50.0;
    q::QuadrupedEnv env(weightless, config, {});
    std::array<double, q::kNumJoints> qd;
    for (int j = 0; j < q::kNumJoints; ++j) qd[j] = 0.2 * std::sin(1.7 * j + 0.3);
    env.SetState(0, {0, 0, 50.0}, {1, 0, 0, 0}, {0.3, 0, 0}, {0.5, -0.3, 0.2}, angles, qd);
    const double e0 = env.MechanicalEnergy(0);
    double drift = 0.0;
    for (int step = 0; step < env.max_episode_steps(); ++step) {
      q::ZeroPolicy(env, actions);
      env.Step(actions);
      drift = std::max(drift, std::abs(env.MechanicalEnergy(0) - e0));
    }
    r.flight_drift = drift / e0;
  }
  // swing: weightless, the targets jump by 0.3 rad
  {
    q::QuadrupedModel weightless = model;
    weightless.gravity = 0.0;
    q::QuadrupedTaskConfig swing = config;
    swing.episode_seconds = 0.5;
    swing.start_pos[2] = 50.0;
    q::QuadrupedEnv env(weightless, swing, {});
    env.Reset(1);
    // +0.3 rad on every joint, as an offset action of 0.6 at scale 0.5
    std::vector<float> jump(q::kActDim, static_cast<float>(0.3 / swing.action_scale));
    for (int step = 0; step < env.max_episode_steps(); ++step) {
      env.Step(jump);
      for (int j = 0; j < q::kNumJoints; ++j) {
        // the joints approach their targets from below
        const double past = env.joint_pos()[j] - env.joint_target()[j];
        r.swing_overshoot = std::max(r.swing_overshoot, past);
        r.swing_max_speed = std::max(r.swing_max_speed, std::abs(env.joint_vel()[j]));
      }
    }
    for (int j = 0; j < q::kNumJoints; ++j) {
      r.swing_final_error =
          std::max(r.swing_final_error, std::abs(env.joint_pos()[j] - env.joint_target()[j]));
    }
  }
  // fall: limp onto the ground
  {
    config.episode_seconds = 2.0;
    config.start_pos[2] = q::StandingHeight(model, angles.data()) + 0.005;
    q::QuadrupedEnv env(model, config, {});
    env.Reset(1);
    const double e0 = env.MechanicalEnergy(0);
    for (int step = 0; step < env.max_episode_steps(); ++step) {
      q::ZeroPolicy(env, actions);
      env.Step(actions);
      r.fall_gain = std::max(r.fall_gain, env.MechanicalEnergy(0) - e0);
      if (env.terminated()[0]) env.ResetDone();  // base contact ends the episode; keep the numbers
    }
  }
  // cost: a standing robot, one thread
  {
    config.episode_seconds = 1000.0;
    q::QuadrupedEnv env(model, config, {});
    env.Reset(1);
    const int steps = std::max(200, static_cast<int>(2000.0 * 240.0 / s.physics_hz));
    for (int k = 0; k < 20; ++k) env.Step(actions);
    const double start = ThreadCpuSeconds();
    for (int k = 0; k < steps; ++k) env.Step(actions);
    const double seconds = ThreadCpuSeconds() - start;
    r.us_per_step = 1e6 * seconds / (static_cast<double>(steps) * env.substeps());
  }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string out_path = argc > 1 ? argv[1] : "quadruped_physics.json";
  const std::string mode = argc > 2 ? argv[2] : "";
  const bool cost_only = mode == "cost";
  std::vector<Setting> settings;
  const auto implicit = q::DriveMode::kImplicitMotor;
  const auto explicit_pd = q::DriveMode::kExplicitPd;
  const q::QuadrupedModel chosen;
  const double chosen_hz = q::RunningConfig().control_hz * q::RunningConfig().physics_substeps;
  if (cost_only) {
    for (int round = 0; round < 3; ++round) {
      settings.push_back({implicit, chosen_hz, 0});
      settings.push_back(
          {implicit, chosen_hz, 0, chosen.kp, chosen.kd, std::numeric_limits<double>::infinity()});
    }
  } else if (mode == "steps") {
    // the chosen drive and solver at the physics steps a task may choose
    for (double hz : {60.0, 120.0, 240.0}) settings.push_back({implicit, hz, 0});
  } else {
    // solver and step, at the chosen gains
    for (q::DriveMode d : {implicit, explicit_pd}) {
      for (double hz : {60.0, 120.0, 180.0, 240.0, 360.0, 480.0}) {
        for (int it : {20, 0}) settings.push_back({d, hz, it});
      }
    }
    // gains, with the direct solver at the coarse steps
    for (double hz : {60.0, 120.0}) {
      for (const auto& [kp, kd] : {std::pair{80.0, 2.0},
                                   {200.0, 2.0},
                                   {200.0, 3.0},
                                   {300.0, 5.0},
                                   {300.0, 6.0},
                                   {400.0, 10.0}}) {
        settings.push_back({implicit, hz, 0, kp, kd});
        settings.push_back({explicit_pd, hz, 0, kp, kd});
      }
    }
  }
  fmt::print(
      "{:<9} {:>5} {:>6} {:>4} {:>4} {:>4} | {:>6} {:>6} {:>8} {:>8} {:>8} {:>7} {:>5} | {:>9} | "
      "{:>9} "
      "{:>7} {:>7} | {:>8} | {:>6}\n",
      "drive", "hz", "iters", "kp", "kd", "tau", "min z", "end z", "slip mm", "pen mm", "sep mm",
      "sag", "up", "flight dE", "swing o/s", "max qd", "err", "fall +J", "us/st");
  nlohmann::json rows = nlohmann::json::array();
  for (const Setting& s : settings) {
    const Result r = Measure(s);
    fmt::print(
        "{:<9} {:>5.0f} {:>6} {:>4.0f} {:>4.1f} {:>4.0f} | {:>6.3f} {:>6.3f} {:>8.2f} {:>8.2f} "
        "{:>8.3f} "
        "{:>7.3f} {:>5} | "
        "{:>9.2e} | {:>9.3f} {:>7.1f} {:>7.4f} | {:>8.2f} | {:>6.1f}\n",
        DriveName(s.drive), s.physics_hz,
        s.iterations == 0 ? "direct" : std::to_string(s.iterations), s.kp, s.kd, s.effort_limit,
        r.stand_min_z, r.stand_final_z, 1e3 * r.slip, 1e3 * r.penetration, 1e3 * r.separation,
        r.knee_sag, r.stood ? "yes" : "no", r.flight_drift, r.swing_overshoot, r.swing_max_speed,
        r.swing_final_error, r.fall_gain, r.us_per_step);
    rows.push_back({{"drive", DriveName(s.drive)},
                    {"physics_hz", s.physics_hz},
                    {"solver_iterations", s.iterations},
                    {"kp", s.kp},
                    {"kd", s.kd},
                    {"effort_limit", std::isinf(s.effort_limit) ? nlohmann::json(nullptr)
                                                                : nlohmann::json(s.effort_limit)},
                    {"stand_min_base_z", r.stand_min_z},
                    {"stand_final_base_z", r.stand_final_z},
                    {"stand_foot_slip_m", r.slip},
                    {"stand_max_penetration_m", r.penetration},
                    {"stand_max_joint_separation_m", r.separation},
                    {"stand_knee_sag_rad", r.knee_sag},
                    {"stood", r.stood},
                    {"flight_energy_drift_relative", r.flight_drift},
                    {"swing_overshoot_rad", r.swing_overshoot},
                    {"swing_max_joint_speed", r.swing_max_speed},
                    {"swing_final_error_rad", r.swing_final_error},
                    {"fall_energy_gain_j", r.fall_gain},
                    {"us_per_physics_step", r.us_per_step}});
  }
  nlohmann::json doc = {{"benchmark", "quadruped_physics"}, {"results", rows}};
  if (!rewardc::bench::WriteJson("quadruped_physics", out_path, doc)) return 1;
  fmt::print("wrote {}\n", out_path);
  return 0;
}
