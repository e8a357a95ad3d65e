#include "sim/quadruped/quadruped.h"

#include <algorithm>
#include <cmath>
#include <string_view>

#include <fmt/format.h>

namespace rewardc::sim::quadruped {
namespace {

using Vec3 = std::array<double, 3>;

Vec3 Add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }

// v rotated about x by a
Vec3 RotX(double a, const Vec3& v) {
  const double c = std::cos(a), s = std::sin(a);
  return {v[0], c * v[1] - s * v[2], s * v[1] + c * v[2]};
}
// v rotated about y by a
Vec3 RotY(double a, const Vec3& v) {
  const double c = std::cos(a), s = std::sin(a);
  return {c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2]};
}

const std::vector<std::string> kCommonObservables = {"robot_pos", "robot_rot", "robot_linvel",
                                                     "robot_angvel", "actions"};

}  // namespace

double QuadrupedModel::DefaultAngle(int joint) const {
  return JointMirrorSign(joint) * default_angles[joint / kNumLegs];
}

std::array<double, 2> QuadrupedModel::Limits(int joint) const {
  const std::array<double, 2>* lf = nullptr;
  switch (joint / kNumLegs) {
    case kHaa: lf = &haa_limits; break;
    case kHfe: lf = &hfe_limits; break;
    default: lf = &kfe_limits; break;
  }
  if (JointMirrorSign(joint) > 0) return *lf;
  return {-(*lf)[1], -(*lf)[0]};
}

LegPoints LegKinematics(const QuadrupedModel& model, int leg, const double* angles) {
  const double haa = angles[JointIndex(kHaa, leg)];
  const double hfe = angles[JointIndex(kHfe, leg)];
  const double kfe = angles[JointIndex(kKfe, leg)];
  LegPoints p;
  p.haa = QuadrupedModel::Mirror(model.haa_offset, leg);
  // each offset turns with every joint above it: R = Rx(haa) Ry(hfe) Ry(kfe)
  p.hfe = Add(p.haa, RotX(haa, QuadrupedModel::Mirror(model.hfe_offset, leg)));
  p.kfe = Add(p.hfe, RotX(haa, RotY(hfe, QuadrupedModel::Mirror(model.kfe_offset, leg))));
  Vec3 foot = QuadrupedModel::Mirror(model.foot_offset, leg);
  foot[2] += model.foot_sphere_lift;
  p.foot_centre = Add(p.kfe, RotX(haa, RotY(hfe + kfe, foot)));
  return p;
}

double StandingHeight(const QuadrupedModel& model, const double* angles) {
  double lowest = 0.0;
  for (int leg = 0; leg < kNumLegs; ++leg) {
    lowest = std::min(lowest, LegKinematics(model, leg, angles).foot_centre[2]);
  }
  return model.foot_radius - lowest;
}

QuadrupedTaskConfig VelocityTrackingConfig() {
  QuadrupedTaskConfig config;
  config.goal = QuadrupedGoal::kTrackVelocity;
  config.target_vel_x = {0.5, 1.5};
  config.observables = kCommonObservables;
  config.observables.push_back("target_vel");
  return config;
}

QuadrupedTaskConfig RunningConfig() {
  QuadrupedTaskConfig config;
  config.goal = QuadrupedGoal::kRunForward;
  config.observables = kCommonObservables;
  return config;
}

QuadrupedTaskConfig WalkingToTargetConfig() {
  QuadrupedTaskConfig config;
  config.goal = QuadrupedGoal::kReachTarget;
  config.target_x = {1.0, 3.0};
  config.target_y = {-1.0, 1.0};
  config.target_z = {0.7, 0.7};
  config.observables = kCommonObservables;
  config.observables.push_back("target_pos");
  return config;
}

int ObservableDim(std::string_view name) {
  if (name == "actions") return kActDim;
  if (name == "robot_rot") return 4;
  if (name == "robot_pos" || name == "robot_linvel" || name == "robot_angvel" ||
      name == "target_vel" || name == "target_pos") {
    return 3;
  }
  return 0;
}

QuadrupedTaskConfig ConfigFromSpec(const tasks::TaskSpec& spec, std::vector<std::string>* errors,
                                   const QuadrupedModel& model) {
  const tasks::ValueMap& env = spec.env;
  const std::string_view id = spec.id;
  QuadrupedGoal goal = QuadrupedGoal::kRunForward;
  if (id.ends_with("velocity_tracking") || env.contains("target_vx") || env.contains("target_vy") ||
      env.contains("target_vz")) {
    goal = QuadrupedGoal::kTrackVelocity;
  } else if (id.ends_with("walking_to_target") || env.contains("target_x") ||
             env.contains("target_y") || env.contains("target_z")) {
    goal = QuadrupedGoal::kReachTarget;
  }
  // start from the task's defaults, then let the file override them
  QuadrupedTaskConfig config = goal == QuadrupedGoal::kTrackVelocity ? VelocityTrackingConfig()
                               : goal == QuadrupedGoal::kReachTarget ? WalkingToTargetConfig()
                                                                     : RunningConfig();
  config.observables.clear();

  CheckKnownEnvKeys(env, "quadruped",
                    {"control_hz", "episode_seconds", "physics_substeps", "start_pos",
                     "start_joint_velocity_noise", "target_x", "target_y", "target_z", "target_vx",
                     "target_vy", "target_vz", "action_scale", "action_increments", "safe_box_min",
                     "safe_box_max", "foot_contacts"},
                    errors);
  ReadPositive(env, "control_hz", &config.control_hz, errors);
  ReadPositive(env, "episode_seconds", &config.episode_seconds, errors);
  ReadWholeNumber(env, "physics_substeps", 1, kMaxPhysicsSubsteps, &config.physics_substeps,
                  errors);
  ReadList(env, "start_pos", 3, config.start_pos.data(), errors);
  ReadNumber(env, "start_joint_velocity_noise", &config.start_joint_velocity_noise, errors);
  ReadInterval(env, "target_x", &config.target_x, errors);
  ReadInterval(env, "target_y", &config.target_y, errors);
  ReadInterval(env, "target_z", &config.target_z, errors);
  ReadInterval(env, "target_vx", &config.target_vel_x, errors);
  ReadInterval(env, "target_vy", &config.target_vel_y, errors);
  ReadInterval(env, "target_vz", &config.target_vel_z, errors);
  ReadPositive(env, "action_scale", &config.action_scale, errors);
  double increments = config.action_mode == ActionMode::kIncremental ? 1.0 : 0.0;
  ReadNumber(env, "action_increments", &increments, errors);
  if (increments != 0.0 && increments != 1.0) {
    ReportEnvError(errors, "env key `action_increments` must be 0 (offsets) or 1 (increments)");
  } else {
    config.action_mode = increments == 1.0 ? ActionMode::kIncremental : ActionMode::kOffset;
  }
  ReadList(env, "safe_box_min", 3, config.safe_box_min.data(), errors);
  ReadList(env, "safe_box_max", 3, config.safe_box_max.data(), errors);
  ReadEitherOr(env, "foot_contacts", "penetrating", "speculative", &config.speculative_contacts,
               errors);

  // Ranges the simulation needs (each message names the bound and why): the
  // physics step count and the episode length must stay countable, the
  // start state finite and within what the drives can produce.
  auto within = [errors](const char* key, double value, double lo, double hi, const char* why) {
    if (!(value >= lo && value <= hi)) {
      ReportEnvError(errors, fmt::format("env key `{}` must be between {} and {} ({}), not {}", key,
                                         lo, hi, why, value));
    }
  };
  within("control_hz", config.control_hz, kMinControlHz, kMaxControlHz,
         "a control step from 1 ms to 1 s");
  if (config.control_hz >= kMinControlHz &&
      !(config.physics_dt() <= kMaxPhysicsStep * (1 + 1e-9))) {
    ReportEnvError(
        errors,
        fmt::format("env keys `control_hz` and `physics_substeps` give a physics step "
                    "of {:.4g} s: it must be at most 1/{:g} s, the longest step "
                    "measured to keep the robot stable (docs/quadruped.md); raise "
                    "`physics_substeps` to at least {}",
                    config.physics_dt(), 1.0 / kMaxPhysicsStep,
                    static_cast<int>(std::ceil(config.control_dt() / kMaxPhysicsStep - 1e-9))));
  }
  within("episode_seconds", config.episode_seconds, config.control_dt(), kMaxEpisodeSeconds,
         "at least one control step, at most an hour");
  within("start_joint_velocity_noise", config.start_joint_velocity_noise, 0.0, model.velocity_limit,
         "the joints' speed limit");
  for (int k = 0; k < 2; ++k) {
    within("start_pos", config.start_pos[k], -kMaxCoordinate, kMaxCoordinate,
           "a finite start in the ground plane");
  }
  for (const auto& [key, range] : {std::pair{"target_x", config.target_x},
                                   {"target_y", config.target_y},
                                   {"target_z", config.target_z},
                                   {"target_vx", config.target_vel_x},
                                   {"target_vy", config.target_vel_y},
                                   {"target_vz", config.target_vel_z}}) {
    within(key, range.lo, -kMaxCoordinate, kMaxCoordinate, "finite targets");
    within(key, range.hi, -kMaxCoordinate, kMaxCoordinate, "finite targets");
  }
  for (int k = 0; k < 3; ++k) {
    // infinite sides are allowed (no bound), NaN and empty boxes are not
    if (!(config.safe_box_min[k] < config.safe_box_max[k])) {
      ReportEnvError(errors, fmt::format("env keys `safe_box_min` and `safe_box_max` must give "
                                         "min < max on every axis, not {} and {} on axis {}",
                                         config.safe_box_min[k], config.safe_box_max[k], "xyz"[k]));
    } else if (!(config.start_pos[k] > config.safe_box_min[k] &&
                 config.start_pos[k] < config.safe_box_max[k])) {
      ReportEnvError(errors,
                     fmt::format("env key `start_pos` lies outside the safe box on axis {}: "
                                 "every episode would end at once",
                                 "xyz"[k]));
    }
  }

  // the feet must not start inside the ground
  std::array<double, kNumJoints> angles;
  for (int j = 0; j < kNumJoints; ++j) angles[j] = model.DefaultAngle(j);
  const double standing = StandingHeight(model, angles.data());
  if (!(config.start_pos[2] >= standing && config.start_pos[2] <= kMaxCoordinate)) {
    ReportEnvError(errors,
                   fmt::format("env key `start_pos` puts the base at z = {}: it must be at least "
                               "the height of the standing robot ({:.3f} m), or the feet start in "
                               "the ground, and finite",
                               config.start_pos[2], standing));
  }

  config.observables = MatchObservables(spec, "quadruped", &ObservableDim, errors);
  return config;
}

}  // namespace rewardc::sim::quadruped
