#include "sim/arm/arm.h"

#include <algorithm>
#include <utility>

#include <fmt/format.h>

namespace rewardc::sim::arm {
namespace {

// Rot_x(alpha) Trans_x(a) Rot_z(q) Trans_z(d): one modified-DH link.
Frame DhLink(double a, double d, double alpha, double q) {
  const double ca = std::cos(alpha), sa = std::sin(alpha);
  const double cq = std::cos(q), sq = std::sin(q);
  Frame f;
  f.r = {cq, -sq, 0.0, sq * ca, cq * ca, -sa, sq * sa, cq * sa, ca};
  f.p = {a, -d * sa, d * ca};
  return f;
}

Frame RotZ(double angle, double dz) {
  const double c = std::cos(angle), s = std::sin(angle);
  Frame f;
  f.r = {c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0};
  f.p = {0.0, 0.0, dz};
  return f;
}

}  // namespace

Frame Frame::operator*(const Frame& b) const {
  Frame out;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      out.r[i * 3 + j] = r[i * 3] * b.r[j] + r[i * 3 + 1] * b.r[3 + j] + r[i * 3 + 2] * b.r[6 + j];
    }
    out.p[i] = r[i * 3] * b.p[0] + r[i * 3 + 1] * b.p[1] + r[i * 3 + 2] * b.p[2] + p[i];
  }
  return out;
}

std::array<double, 3> Frame::Apply(const std::array<double, 3>& x) const {
  std::array<double, 3> out;
  for (int i = 0; i < 3; ++i)
    out[i] = r[i * 3] * x[0] + r[i * 3 + 1] * x[1] + r[i * 3 + 2] * x[2] + p[i];
  return out;
}

Frame Frame::Inverse() const {
  Frame out;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out.r[i * 3 + j] = r[j * 3 + i];
  }
  for (int i = 0; i < 3; ++i) {
    out.p[i] = -(out.r[i * 3] * p[0] + out.r[i * 3 + 1] * p[1] + out.r[i * 3 + 2] * p[2]);
  }
  return out;
}

void ForwardKinematics(const ArmModel& model, const std::array<double, 3>& base_pos,
                       const JointVector& q, ArmPose* pose) {
  Frame f;
  f.p = base_pos;
  for (int i = 0; i < kArmJoints; ++i) {
    f = f * DhLink(model.dh_a[i], model.dh_d[i], model.dh_alpha[i], q[i]);
    pose->joint[i] = f;
  }
  pose->tcp = f * RotZ(model.hand_yaw, model.flange_d + model.tcp_d);
}

void TcpJacobian(const ArmPose& pose, std::array<double, 6 * kArmJoints>* jacobian) {
  const std::array<double, 3>& p = pose.tcp.p;
  for (int i = 0; i < kArmJoints; ++i) {
    const std::array<double, 3> z = pose.joint[i].Axis(2);
    const std::array<double, 3>& o = pose.joint[i].p;
    const double d[3] = {p[0] - o[0], p[1] - o[1], p[2] - o[2]};
    const double lin[3] = {z[1] * d[2] - z[2] * d[1], z[2] * d[0] - z[0] * d[2],
                           z[0] * d[1] - z[1] * d[0]};
    for (int k = 0; k < 3; ++k) {
      (*jacobian)[k * kArmJoints + i] = lin[k];
      (*jacobian)[(3 + k) * kArmJoints + i] = z[k];
    }
  }
}

// Backward Euler on I qdd = kp (target - q) - kd qd:
//   I (v' - v) / h = kp (target - q - h v') - kd v'
// gives v' in closed form; the torque that produced it is I (v' - v) / h.
void StepJointDrive(const ArmModel& model, int j, double target, double h, double* q, double* qd) {
  const double inertia = model.drive_inertia[j];
  const double kp = model.drive_kp;
  const double kd = model.drive_kd;
  double v =
      (*qd + h / inertia * kp * (target - *q)) / (1.0 + h * kd / inertia + h * h * kp / inertia);
  const double torque = inertia * (v - *qd) / h;
  if (torque > model.tau_max[j]) v = *qd + h * model.tau_max[j] / inertia;
  if (torque < -model.tau_max[j]) v = *qd - h * model.tau_max[j] / inertia;
  v = std::clamp(v, -model.qd_max[j], model.qd_max[j]);
  double next = *q + h * v;
  if (next > model.q_max[j]) {
    next = model.q_max[j];
    v = 0.0;
  } else if (next < model.q_min[j]) {
    next = model.q_min[j];
    v = 0.0;
  }
  *q = next;
  *qd = v;
}

ArmTaskConfig CatchingConfig() {
  ArmTaskConfig config;  // the defaults are the catching scene's
  // 480 Hz: at 240 Hz a ball meeting the 2 cm floor at 8 m/s passes through
  // it (docs/fidelity-arm.md, "Tunnelling"; the tunnelling tests)
  config.substeps = 8;
  // a basket set down on the ground ends the episode (arm.h)
  config.terminate_arm_touching_ground = true;
  config.observables = {"ball_pos", "ball_vel", "container_pos", "container_rot", "actions"};
  return config;
}

ArmTaskConfig BalancingConfig() {
  ArmTaskConfig config;
  config.scene = ArmScene::kPlate;
  // 360 Hz: at 120 Hz a 2 cm ball meeting the 2 cm tray at 8 m/s passes
  // through it (docs/fidelity-arm.md, "Tunnelling")
  config.substeps = 6;
  config.tool_nominal_pos = {0.35, 0.0, 1.0};
  config.ball_radius = 0.02;
  config.ball_mass = 0.15;  // [UP]
  config.ball_start_x = {0.2, 0.5};
  config.ball_start_y = {-0.15, 0.15};
  config.ball_start_z = {1.5, 1.5};
  config.ball_start_vx = config.ball_start_vy = config.ball_start_vz = {0.0, 0.0};
  // upstream: the ball below z = 0.5 or 0.54 m from the tool
  config.terminate_ball_z_below = 0.5;
  config.terminate_ball_tool_distance_above = 0.54;
  config.observables = {"ball_pos", "ball_vel", "tray_pos", "tray_rot", "actions"};
  return config;
}

ArmTaskConfig PushingConfig() {
  ArmTaskConfig config;
  config.scene = ArmScene::kTable;
  config.substeps = 2;  // 120 Hz, as upstream: the table is 0.4 m thick, the ball slow
  config.start_q = {1.157, -1.066, -0.155, -2.239, -1.841, 1.003, 0.469};  // [UP]
  config.start_q_noise = 0.125;                                            // [UP]
  config.ball_radius = 0.04;
  // upstream gives density 100 kg/m^3 and no mass: 100 * 4/3 pi 0.04^3
  config.ball_mass = 100.0 * 4.0 / 3.0 * M_PI * 0.04 * 0.04 * 0.04;
  config.ball_start_x = {0.4, 0.6};
  config.ball_start_y = {-0.1, 0.1};
  config.ball_start_z = {0.45, 0.45};
  config.ball_start_vx = config.ball_start_vy = config.ball_start_vz = {0.0, 0.0};
  config.terminate_ball_z_below = 0.1;  // [UP]
  config.observables = {"gripper_pos",    "ball_pos", "hole_pos",
                        "ball_start_pos", "ball_vel", "actions"};
  return config;
}

int ArmObservableDim(std::string_view name) {
  if (name == "container_rot" || name == "tray_rot") return 4;
  if (name == "ball_pos" || name == "ball_vel" || name == "ball_angvel" ||
      name == "ball_start_pos" || name == "container_pos" || name == "tray_pos" ||
      name == "gripper_pos" || name == "hole_pos") {
    return 3;
  }
  if (name == "joint_pos" || name == "joint_vel" || name == "actions") return kArmJoints;
  return 0;
}

namespace {

constexpr std::string_view kBasketKeys[] = {"container_nominal_pos", "container_inner_half_width",
                                            "container_wall_height"};
constexpr std::string_view kPlateKeys[] = {"tray_nominal_pos", "tray_radius"};
constexpr std::string_view kTableKeys[] = {"table_top_z", "table_top_x",  "table_top_y", "hole_x",
                                           "hole_y",      "hole_floor_z", "hole_pos"};

template <size_t N>
bool HasAny(const tasks::ValueMap& env, const std::string_view (&keys)[N]) {
  for (std::string_view key : keys) {
    if (env.contains(std::string(key))) return true;
  }
  return false;
}

// The observables a scene can fill: the tool names of the other scenes do
// not fit it.
bool FitsScene(std::string_view name, ArmScene scene) {
  if (name.starts_with("container_")) return scene == ArmScene::kBasket;
  if (name.starts_with("tray_")) return scene == ArmScene::kPlate;
  if (name == "hole_pos") return scene == ArmScene::kTable;
  return true;
}

const char* SceneName(ArmScene scene) {
  switch (scene) {
    case ArmScene::kBasket: return "basket (ball catching)";
    case ArmScene::kPlate: return "tray (ball balancing)";
    case ArmScene::kTable: return "table (ball pushing)";
  }
  return "";
}

// Keeps the names the scene can fill and reports the others.
std::vector<std::string> KeepSceneNames(std::vector<std::string> names, ArmScene scene,
                                        std::vector<std::string>* errors) {
  std::vector<std::string> kept;
  for (std::string& name : names) {
    if (FitsScene(name, scene)) {
      kept.push_back(std::move(name));
    } else {
      ReportEnvError(errors, fmt::format("observable `{}` does not exist in the {} scene", name,
                                         SceneName(scene)));
    }
  }
  return kept;
}

}  // namespace

ArmTaskConfig ConfigFromSpec(const tasks::TaskSpec& spec, std::vector<std::string>* errors) {
  const tasks::ValueMap& env = spec.env;
  const bool basket = HasAny(env, kBasketKeys);
  const bool plate = HasAny(env, kPlateKeys);
  const bool table = HasAny(env, kTableKeys);
  ArmTaskConfig config = CatchingConfig();
  if (basket + plate + table != 1) {
    ReportEnvError(errors,
                   basket + plate + table == 0
                       ? "the manipulator env needs a scene: give container_nominal_pos (a basket, "
                         "ball catching), tray_nominal_pos (a tray, ball balancing) or table_top_z "
                         "(a table with a hole, ball pushing)"
                       : "the manipulator env has settings of more than one scene (container_*: "
                         "basket, tray_*: tray, table_* / hole_*: table); give one");
  }
  if (plate) config = BalancingConfig();
  if (table && !basket && !plate) config = PushingConfig();
  config.observables.clear();

  CheckKnownEnvKeys(env, "manipulator",
                    {"control_hz",
                     "episode_seconds",
                     "physics_substeps",
                     "arm_base_pos",
                     "arm_start_q",
                     "arm_start_q_noise",
                     "container_nominal_pos",
                     "container_inner_half_width",
                     "container_wall_height",
                     "tray_nominal_pos",
                     "tray_radius",
                     "table_top_z",
                     "table_top_x",
                     "table_top_y",
                     "hole_x",
                     "hole_y",
                     "hole_floor_z",
                     "hole_pos",
                     "ball_radius",
                     "ball_mass",
                     "ball_friction",
                     "ball_restitution",
                     "ball_start_x",
                     "ball_start_y",
                     "ball_start_z",
                     "ball_start_vx",
                     "ball_start_vy",
                     "ball_start_vz",
                     "ball_start_vel",
                     "terminate_ball_z_below",
                     "terminate_ball_tool_distance_above",
                     "terminate_arm_touching_ground"},
                    errors);

  ReadPositive(env, "control_hz", &config.control_hz, errors);
  ReadPositive(env, "episode_seconds", &config.episode_seconds, errors);
  ReadWholeNumber(env, "physics_substeps", 1, 64, &config.substeps, errors);
  ReadList(env, "arm_base_pos", 3, config.base_pos.data(), errors);
  const ArmModel model;
  JointVector q = config.start_q;
  ReadList(env, "arm_start_q", kArmJoints, q.data(), errors);
  bool q_ok = true;
  for (int j = 0; j < kArmJoints; ++j) {
    if (!(q[j] >= model.q_min[j] && q[j] <= model.q_max[j])) {
      ReportEnvError(errors, fmt::format("env key `arm_start_q`: joint {} at {} rad is outside its "
                                         "limits [{}, {}]",
                                         j + 1, q[j], model.q_min[j], model.q_max[j]));
      q_ok = false;
    }
  }
  if (q_ok) config.start_q = q;
  double noise = config.start_q_noise;
  ReadNumber(env, "arm_start_q_noise", &noise, errors);
  if (!(noise >= 0.0 && noise <= 1.0)) {
    ReportEnvError(errors, "env key `arm_start_q_noise` must be from 0 to 1 rad");
  } else {
    config.start_q_noise = noise;
  }

  // the tool
  ReadList(env, "container_nominal_pos", 3, config.tool_nominal_pos.data(), errors);
  ReadList(env, "tray_nominal_pos", 3, config.tool_nominal_pos.data(), errors);
  ReadPositive(env, "container_inner_half_width", &config.container_inner_half_width, errors);
  ReadPositive(env, "container_wall_height", &config.container_wall_height, errors);
  ReadPositive(env, "tray_radius", &config.tray_radius, errors);

  // the table
  ReadNumber(env, "table_top_z", &config.table_top_z, errors);
  ReadInterval(env, "table_top_x", &config.table_top_x, errors);
  ReadInterval(env, "table_top_y", &config.table_top_y, errors);
  ReadInterval(env, "hole_x", &config.hole_x, errors);
  ReadInterval(env, "hole_y", &config.hole_y, errors);
  ReadNumber(env, "hole_floor_z", &config.hole_floor_z, errors);
  ReadList(env, "hole_pos", 3, config.hole_pos.data(), errors);
  if (config.scene == ArmScene::kTable) {
    if (!(config.hole_floor_z > 0.0 && config.hole_floor_z < config.table_top_z)) {
      ReportEnvError(errors,
                     "env keys `hole_floor_z` and `table_top_z` must satisfy 0 < floor < top");
    }
    if (!(config.table_top_x.lo < config.table_top_x.hi && config.hole_x.lo < config.hole_x.hi &&
          config.hole_x.lo >= config.table_top_x.hi)) {
      ReportEnvError(errors,
                     "env keys `table_top_x` and `hole_x`: the hole must lie beyond the "
                     "table top along +x (table_top_x.hi <= hole_x.lo)");
    }
    if (!(config.hole_y.lo > config.table_top_y.lo && config.hole_y.hi < config.table_top_y.hi)) {
      ReportEnvError(errors,
                     "env keys `table_top_y` and `hole_y`: the hole must lie inside the "
                     "table's width");
    }
  }

  // the ball
  ReadPositive(env, "ball_radius", &config.ball_radius, errors);
  ReadPositive(env, "ball_mass", &config.ball_mass, errors);
  ReadNumber(env, "ball_friction", &config.ball_friction, errors);
  ReadNumber(env, "ball_restitution", &config.ball_restitution, errors);
  if (!(config.ball_friction >= 0.0)) {
    ReportEnvError(errors, "env key `ball_friction` must be >= 0");
    config.ball_friction = 1.0;
  }
  if (!(config.ball_restitution >= 0.0 && config.ball_restitution <= 1.0)) {
    ReportEnvError(errors, "env key `ball_restitution` must be from 0 to 1");
    config.ball_restitution = 0.0;
  }
  ReadInterval(env, "ball_start_x", &config.ball_start_x, errors);
  ReadInterval(env, "ball_start_y", &config.ball_start_y, errors);
  ReadInterval(env, "ball_start_z", &config.ball_start_z, errors);
  ReadInterval(env, "ball_start_vx", &config.ball_start_vx, errors);
  ReadInterval(env, "ball_start_vy", &config.ball_start_vy, errors);
  ReadInterval(env, "ball_start_vz", &config.ball_start_vz, errors);
  if (env.contains("ball_start_vel")) {
    double v[3] = {config.ball_start_vx.lo, config.ball_start_vy.lo, config.ball_start_vz.lo};
    ReadList(env, "ball_start_vel", 3, v, errors);
    config.ball_start_vx = {v[0], v[0]};
    config.ball_start_vy = {v[1], v[1]};
    config.ball_start_vz = {v[2], v[2]};
  }
  ReadNumber(env, "terminate_ball_z_below", &config.terminate_ball_z_below, errors);
  ReadPositive(env, "terminate_ball_tool_distance_above",
               &config.terminate_ball_tool_distance_above, errors);
  ReadBool(env, "terminate_arm_touching_ground", &config.terminate_arm_touching_ground, errors);

  // the task's observables, then its evaluation-only signals
  config.observables =
      KeepSceneNames(MatchObservables(spec.observables, "manipulator", &ArmObservableDim, errors),
                     config.scene, errors);
  for (std::string& name :
       KeepSceneNames(MatchObservables(spec.eval_signals, "manipulator", &ArmObservableDim, errors),
                      config.scene, errors)) {
    config.observables.push_back(std::move(name));
  }
  return config;
}

}  // namespace rewardc::sim::arm
