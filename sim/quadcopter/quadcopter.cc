#include "sim/quadcopter/quadcopter.h"

#include <algorithm>
#include <string_view>
#include <utility>
#include <variant>

#include <fmt/format.h>

namespace rewardc::sim {
namespace {

const std::vector<std::string> kPositionTaskObservables = {
    "copter_pos", "copter_rot", "target_pos", "copter_angvels", "actions", "copter_linvels"};

}  // namespace

QuadcopterTaskConfig HoveringConfig() {
  QuadcopterTaskConfig config;
  config.observables = kPositionTaskObservables;
  return config;
}

QuadcopterTaskConfig WindFieldConfig() {
  QuadcopterTaskConfig config = HoveringConfig();
  config.target_x = {1.0, 2.0};
  config.wind_region_x = {0.2, 0.6};
  config.wind_force = {0.1, 0.0, 0.0};
  return config;
}

QuadcopterTaskConfig VelocityTrackingConfig() {
  QuadcopterTaskConfig config;
  config.goal = QuadcopterGoal::kTrackVelocity;
  config.target_x = {0.0, 0.0};
  config.target_y = {0.0, 0.0};
  config.target_z = {1.0, 1.0};  // the height to hold
  config.target_vel_x = {0.5, 1.0};
  config.target_vel_y = {0.5, 1.0};
  config.target_vel_z = {0.0, 0.0};
  // Up to 7 s at up to 1 m/s per axis: a box wide enough not to end a good
  // episode early.
  config.safe_box_min = {-20.0, -20.0, 0.5};
  config.safe_box_max = {20.0, 20.0, 5.0};
  // as the position tasks, with the target velocity in place of the target point
  config.observables = {"copter_pos",     "copter_rot", "target_vel",
                        "copter_angvels", "actions",    "copter_linvels"};
  return config;
}

int QuadcopterObservableDim(std::string_view name) {
  if (name == "copter_rot" || name == "actions") return 4;
  if (name == "copter_pos" || name == "target_pos" || name == "copter_angvels" ||
      name == "copter_linvels" || name == "target_vel") {
    return 3;
  }
  return 0;
}

QuadcopterTaskConfig ConfigFromSpec(const tasks::TaskSpec& spec, std::vector<std::string>* errors) {
  const tasks::ValueMap& env = spec.env;
  bool track_velocity = std::string_view(spec.id).ends_with("velocity_tracking");
  for (const char* key :
       {"target_vel_x", "target_vel_y", "target_vel_z", "target_vx", "target_vy", "target_vz"}) {
    if (env.contains(key)) track_velocity = true;
  }
  // start from the task's defaults, then let the file override them
  QuadcopterTaskConfig config = track_velocity ? VelocityTrackingConfig() : HoveringConfig();
  config.observables.clear();

  CheckKnownEnvKeys(
      env, "quadcopter",
      {"control_hz", "episode_seconds", "start_pos", "target_x", "target_y", "target_z",
       "hover_height", "target_vel_x", "target_vel_y", "target_vel_z", "target_vx", "target_vy",
       "target_vz", "safe_box_min", "safe_box_max", "wind_force", "wind_region_x", "wind_region_y",
       "wind_region_z", "wind_x_min", "wind_x_max", "policy_target", "actions_observable",
       // model constants (ModelFromSpec)
       "mass", "inertia", "arm_length", "thrust_to_weight", "motor_time_constant",
       "yaw_torque_per_thrust", "thrust_noise", "linear_drag", "angular_drag", "thrust_frame"},
      errors);

  ReadPositive(env, "control_hz", &config.control_hz, errors);
  ReadPositive(env, "episode_seconds", &config.episode_seconds, errors);
  ReadList(env, "start_pos", 3, config.start_pos.data(), errors);
  ReadInterval(env, "target_x", &config.target_x, errors);
  ReadInterval(env, "target_y", &config.target_y, errors);
  ReadInterval(env, "target_z", &config.target_z, errors);
  double hover_height = config.target_z.lo;
  if (env.contains("hover_height")) {
    ReadNumber(env, "hover_height", &hover_height, errors);
    config.target_z = {hover_height, hover_height};
  }
  // target velocity: target_vel_x or its short form target_vx (and y, z)
  ReadInterval(env, "target_vel_x", &config.target_vel_x, errors);
  ReadInterval(env, "target_vel_y", &config.target_vel_y, errors);
  ReadInterval(env, "target_vel_z", &config.target_vel_z, errors);
  ReadInterval(env, "target_vx", &config.target_vel_x, errors);
  ReadInterval(env, "target_vy", &config.target_vel_y, errors);
  ReadInterval(env, "target_vz", &config.target_vel_z, errors);
  ReadList(env, "safe_box_min", 3, config.safe_box_min.data(), errors);
  ReadList(env, "safe_box_max", 3, config.safe_box_max.data(), errors);
  ReadList(env, "wind_force", 3, config.wind_force.data(), errors);
  ReadInterval(env, "wind_region_x", &config.wind_region_x, errors);
  // the wind region's x range may also be given as two numbers
  ReadNumber(env, "wind_x_min", &config.wind_region_x.lo, errors);
  ReadNumber(env, "wind_x_max", &config.wind_region_x.hi, errors);
  if (config.wind_region_x.lo > config.wind_region_x.hi) {
    ReportEnvError(errors, "env keys `wind_x_min` and `wind_x_max` must satisfy min <= max");
  }
  ReadInterval(env, "wind_region_y", &config.wind_region_y, errors);
  ReadInterval(env, "wind_region_z", &config.wind_region_z, errors);

  ReadEitherOr(env, "policy_target", "relative", "absolute", &config.absolute_target_obs, errors);
  ReadEitherOr(env, "actions_observable", "clamped", "raw", &config.raw_actions_observable, errors);

  config.observables = MatchObservables(spec, "quadcopter", &QuadcopterObservableDim, errors);
  return config;
}

QuadcopterModel ModelFromSpec(const tasks::TaskSpec& spec, const QuadcopterModel& model,
                              std::vector<std::string>* errors) {
  const tasks::ValueMap& env = spec.env;
  QuadcopterModel m = model;
  ReadPositive(env, "mass", &m.mass, errors);
  ReadPositive(env, "arm_length", &m.arm_length, errors);
  ReadPositive(env, "thrust_to_weight", &m.thrust_to_weight, errors);
  ReadPositive(env, "motor_time_constant", &m.motor_time_constant, errors);
  double inertia[3] = {m.inertia_xx, m.inertia_yy, m.inertia_zz};
  ReadList(env, "inertia", 3, inertia, errors);
  if (inertia[0] > 0.0 && inertia[1] > 0.0 && inertia[2] > 0.0) {
    m.inertia_xx = inertia[0];
    m.inertia_yy = inertia[1];
    m.inertia_zz = inertia[2];
  } else {
    ReportEnvError(errors, "env key `inertia` must be three positive numbers");
  }
  ReadNonNegative(env, "yaw_torque_per_thrust", &m.yaw_torque_per_thrust, errors);
  ReadNonNegative(env, "thrust_noise", &m.thrust_noise, errors);
  ReadNonNegative(env, "linear_drag", &m.linear_drag, errors);
  ReadNonNegative(env, "angular_drag", &m.angular_drag, errors);
  bool transposed = m.thrust_frame == ThrustFrame::kTransposedR;
  ReadEitherOr(env, "thrust_frame", "body_z", "transposed", &transposed, errors);
  m.thrust_frame = transposed ? ThrustFrame::kTransposedR : ThrustFrame::kBodyZ;
  return m;
}

// Forward map, with l = rotor_offset and k = yaw_torque_per_thrust:
//   T     = sum f_i
//   tau_x = sum  y_i f_i = l sum dirY_i f_i
//   tau_y = sum -x_i f_i = -l sum dirX_i f_i
//   tau_z = k sum spin_i f_i
void MixForward(const QuadcopterModel& model, const double thrust[4], double* total_thrust,
                double torque[3]) {
  const double l = model.rotor_offset();
  const double k = model.yaw_torque_per_thrust;
  double t = 0.0, tx = 0.0, ty = 0.0, tz = 0.0;
  for (int i = 0; i < 4; ++i) {
    t += thrust[i];
    tx += kRotorDirY[i] * thrust[i];
    ty -= kRotorDirX[i] * thrust[i];
    tz += kRotorSpin[i] * thrust[i];
  }
  *total_thrust = t;
  torque[0] = l * tx;
  torque[1] = l * ty;
  torque[2] = k * tz;
}

// The rows (1, dirY, -dirX, spin) of the forward map are mutually orthogonal
// with squared norm 4, so the inverse is the transpose divided by 4.
void MixInverse(const QuadcopterModel& model, double total_thrust, const double torque[3],
                double thrust[4]) {
  const double l = model.rotor_offset();
  const double k = model.yaw_torque_per_thrust;
  const double ux = torque[0] / l;
  const double uy = torque[1] / l;
  const double uz = k > 0.0 ? torque[2] / k : 0.0;  // no yaw torque to ask for without drag
  for (int i = 0; i < 4; ++i) {
    thrust[i] =
        0.25 * (total_thrust + kRotorDirY[i] * ux - kRotorDirX[i] * uy + kRotorSpin[i] * uz);
  }
}

}  // namespace rewardc::sim
