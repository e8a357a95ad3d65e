#include "sim/quadcopter/quadcopter_env.h"

#include "sim/quadcopter/quadcopter_controllers.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

namespace rewardc::sim {
namespace {

int PolicyObsDim(const QuadcopterTaskConfig& config) {
  const bool velocity = config.goal == QuadcopterGoal::kTrackVelocity;
  if (config.absolute_target_obs) return velocity ? 20 : 21;
  return velocity ? 19 : 18;
}

// Clamps an action to [-1, 1]; NaN becomes -1 (rotor off).
double ClampAction(float a) {
  if (!(a >= -1.0f)) return -1.0;
  return a > 1.0f ? 1.0 : static_cast<double>(a);
}

bool InsideBox(const double p[3], const std::array<double, 3>& lo,
               const std::array<double, 3>& hi) {
  for (int k = 0; k < 3; ++k) {
    // written so that NaN counts as outside
    if (!(p[k] >= lo[k] && p[k] <= hi[k])) return false;
  }
  return true;
}

}  // namespace

QuadcopterEnv::QuadcopterEnv(const QuadcopterModel& model, const QuadcopterTaskConfig& config,
                             const QuadcopterEnvOptions& options)
    : BatchEnv({.num_envs = options.num_envs,
                .num_threads = options.num_threads,
                .obs_dim = PolicyObsDim(config),
                .act_dim = kQuadcopterActDim,
                .control_dt = config.control_dt(),
                .max_episode_steps = config.max_episode_steps()}),
      model_(model),
      config_(config) {
  assert(model_.substeps >= 1 && "at least one physics step per control step");
  // the named observables, in the task's order
  for (const std::string& name : config_.observables) {
    const int dim = QuadcopterObservableDim(name);
    assert(dim > 0 && "every configured observable is one the env can fill");
    const int offset = AddObservable(name, dim);
    if (name == "copter_pos") off_copter_pos_ = offset;
    if (name == "copter_rot") off_copter_rot_ = offset;
    if (name == "target_pos") off_target_pos_ = offset;
    if (name == "copter_angvels") off_angvels_ = offset;
    if (name == "actions") off_actions_ = offset;
    if (name == "copter_linvels") off_linvels_ = offset;
    if (name == "target_vel") off_target_vel_ = offset;
  }
  AllocateObservables();
  const int n = num_envs();

  const double h = config_.control_dt() / model_.substeps;
  motor_gain_ = 1.0 - std::exp(-h / model_.motor_time_constant);

  // one world with one body per env: envs never interact
  worlds_.resize(n);
  bodies_.resize(n);
  dMass mass;
  dMassSetParameters(&mass, model_.mass, 0, 0, 0, model_.inertia_xx, model_.inertia_yy,
                     model_.inertia_zz, 0, 0, 0);
  for (int i = 0; i < n; ++i) {
    worlds_[i] = std::make_unique<OdeWorld>();
    dWorldSetGravity(worlds_[i]->id(), 0, 0, -model_.gravity);
    bodies_[i] = dBodyCreate(worlds_[i]->id());
    dBodySetMass(bodies_[i], &mass);
  }

  pos_.assign(n * 3, 0.0);
  quat_.assign(n * 4, 0.0);
  rot_.assign(n * 9, 0.0);
  linvel_.assign(n * 3, 0.0);
  angvel_.assign(n * 3, 0.0);
  target_pos_.assign(n * 3, 0.0);
  target_vel_.assign(n * 3, 0.0);
  rotor_speed_.assign(n * 4, 0.0);
  last_action_.assign(n * 4, 0.0);
  Reset(0);
}

QuadcopterEnv::~QuadcopterEnv() {
  StopWorkers();  // no worker touches a world past this point
  worlds_.clear();
}

std::vector<std::string> QuadcopterEnv::ScriptedPolicyNames() const {
  return sim::ScriptedPolicyNames();
}

bool QuadcopterEnv::ScriptedActions(std::string_view name, std::span<float> actions) const {
  return RunScripted(FindScriptedPolicy(name), *this, actions);
}

void QuadcopterEnv::ResetEnv(int i) {
  base::Rng& gen = rng(i);
  // the six draws happen in every task, so streams line up across tasks
  double* tp = &target_pos_[i * 3];
  double* tv = &target_vel_[i * 3];
  DrawPoint(gen, config_.target_x, config_.target_y, config_.target_z, tp);
  DrawPoint(gen, config_.target_vel_x, config_.target_vel_y, config_.target_vel_z, tv);

  // at rest, level, motors stopped
  dBodyID body = bodies_[i];
  dBodySetPosition(body, config_.start_pos[0], config_.start_pos[1], config_.start_pos[2]);
  const dQuaternion identity = {1, 0, 0, 0};
  dBodySetQuaternion(body, identity);
  dBodySetLinearVel(body, 0, 0, 0);
  dBodySetAngularVel(body, 0, 0, 0);
  dBodySetForce(body, 0, 0, 0);
  dBodySetTorque(body, 0, 0, 0);
  std::fill_n(&rotor_speed_[i * 4], 4, 0.0);
  std::fill_n(&last_action_[i * 4], 4, 0.0);
  ReadBodyState(i);
  WriteOutputs(i);
}

bool QuadcopterEnv::StepEnv(int i, const float* action) {
  dWorldID world = worlds_[i]->id();
  dBodyID body = bodies_[i];
  double* speed = &rotor_speed_[i * 4];
  double* act = &last_action_[i * 4];

  // commands and this step's thrust noise
  double command[4];                       // (4) thrust fraction in [0, 1]
  double speed_target[4];                  // (4) steady-state rotor speed for the command
  double noise[4] = {0.0, 0.0, 0.0, 0.0};  // (4) added to the thrust fraction
  for (int k = 0; k < 4; ++k) {
    const double clamped = ClampAction(action[k]);
    act[k] = config_.raw_actions_observable && std::isfinite(action[k]) ? action[k] : clamped;
    command[k] = 0.5 * (clamped + 1.0);
    speed_target[k] = std::sqrt(command[k]);
  }
  if (model_.thrust_noise > 0.0) {
    base::Rng& gen = rng(i);
    for (int k = 0; k < 4; ++k) noise[k] = model_.thrust_noise * command[k] * gen.Normal();
  }

  const double h = config_.control_dt() / model_.substeps;
  const double max_thrust = model_.max_rotor_thrust();
  for (int s = 0; s < model_.substeps; ++s) {
    // motor lag, then thrust per rotor
    double thrust[4];  // (4) N
    for (int k = 0; k < 4; ++k) {
      speed[k] += motor_gain_ * (speed_target[k] - speed[k]);
      thrust[k] = max_thrust * std::clamp(speed[k] * speed[k] + noise[k], 0.0, 1.0);
    }
    double total = 0.0;
    double torque[3];  // (3) body frame, N m
    MixForward(model_, thrust, &total, torque);
    if (model_.thrust_frame == ThrustFrame::kBodyZ) {
      dBodyAddRelForce(body, 0, 0, total);
      dBodyAddRelTorque(body, torque[0], torque[1], torque[2]);
    } else {
      // upstream's: each thrust along R^T e_z (the third row of R, world
      // frame), applied at its rotor; only the yaw drag torque stays a torque
      const dReal* r = dBodyGetRotation(body);  // 3 x 4, row-major, padded
      const double l = model_.rotor_offset();
      for (int k = 0; k < 4; ++k) {
        dBodyAddForceAtRelPos(body, thrust[k] * r[8], thrust[k] * r[9], thrust[k] * r[10],
                              l * kRotorDirX[k], l * kRotorDirY[k], 0.0);
      }
      dBodyAddRelTorque(body, 0, 0, torque[2]);
    }

    // drag and wind, world frame
    const dReal* p = dBodyGetPosition(body);
    const dReal* v = dBodyGetLinearVel(body);
    const dReal* w = dBodyGetAngularVel(body);
    double force[3] = {-model_.linear_drag * v[0], -model_.linear_drag * v[1],
                       -model_.linear_drag * v[2]};
    if (config_.wind_region_x.Contains(p[0]) && config_.wind_region_y.Contains(p[1]) &&
        config_.wind_region_z.Contains(p[2])) {
      for (int k = 0; k < 3; ++k) force[k] += config_.wind_force[k];
    }
    dBodyAddForce(body, force[0], force[1], force[2]);
    dBodyAddTorque(body, -model_.angular_drag * w[0], -model_.angular_drag * w[1],
                   -model_.angular_drag * w[2]);
    dWorldStep(world, h);
  }

  ReadBodyState(i);
  WriteOutputs(i);
  return Failed(i);
}

void QuadcopterEnv::ReadBodyState(int i) {
  dBodyID body = bodies_[i];
  const dReal* p = dBodyGetPosition(body);
  const dReal* q = dBodyGetQuaternion(body);  // ODE order: w, x, y, z
  const dReal* r = dBodyGetRotation(body);    // 3 x 4, row-major, padded
  const dReal* v = dBodyGetLinearVel(body);
  const dReal* w = dBodyGetAngularVel(body);
  for (int k = 0; k < 3; ++k) {
    pos_[i * 3 + k] = p[k];
    linvel_[i * 3 + k] = v[k];
    angvel_[i * 3 + k] = w[k];
    for (int c = 0; c < 3; ++c) rot_[i * 9 + k * 3 + c] = r[k * 4 + c];
  }
  for (int k = 0; k < 4; ++k) quat_[i * 4 + k] = q[k];
}

bool QuadcopterEnv::Failed(int i) const {
  const double* p = &pos_[i * 3];
  bool failed = !InsideBox(p, config_.safe_box_min, config_.safe_box_max);
  // R[2][2] is the world-z component of the body z axis
  if (config_.terminate_when_flipped && !(rot_[i * 9 + 8] >= 0.0)) failed = true;
  return failed;
}

void QuadcopterEnv::WriteOutputs(int i) {
  const double* p = &pos_[i * 3];
  const double* r = &rot_[i * 9];
  const double* v = &linvel_[i * 3];
  const double* w = &angvel_[i * 3];
  const double* tp = &target_pos_[i * 3];
  const double* tv = &target_vel_[i * 3];

  // policy observation
  float* o = policy_obs_row(i);
  const bool velocity = config_.goal == QuadcopterGoal::kTrackVelocity;
  const double* goal = velocity ? tv : tp;
  const double* own = velocity ? v : p;
  for (int k = 0; k < 3; ++k) {
    o[k] = static_cast<float>(config_.absolute_target_obs ? goal[k] : goal[k] - own[k]);
  }
  for (int c = 0; c < 3; ++c) {  // column c of R is body axis c
    for (int k = 0; k < 3; ++k) o[3 + 3 * c + k] = static_cast<float>(r[k * 3 + c]);
  }
  for (int k = 0; k < 3; ++k) {
    o[12 + k] = static_cast<float>(v[k]);
    o[15 + k] = static_cast<float>(w[k] * kAngVelObsScale);
  }
  if (config_.absolute_target_obs) {
    if (velocity) {
      o[18] = static_cast<float>(tp[2]);
      o[19] = static_cast<float>(p[2]);
    } else {
      for (int k = 0; k < 3; ++k) o[18 + k] = static_cast<float>(p[k]);
    }
  } else if (velocity) {
    o[18] = static_cast<float>(tp[2] - p[2]);
  }

  // named observables
  auto put = [this, i](int offset, const double* values, int dim) {
    PutObservable(offset, i, values, dim);
  };
  put(off_copter_pos_, p, 3);
  put(off_copter_rot_, &quat_[i * 4], 4);
  put(off_target_pos_, tp, 3);
  put(off_angvels_, w, 3);
  put(off_actions_, &last_action_[i * 4], 4);
  put(off_linvels_, v, 3);
  put(off_target_vel_, tv, 3);
}

std::unique_ptr<QuadcopterEnv> MakeQuadcopterEnv(const tasks::TaskSpec& spec,
                                                 const QuadcopterEnvOptions& options,
                                                 std::vector<std::string>* errors,
                                                 const QuadcopterModel& model) {
  std::vector<std::string> local;
  std::vector<std::string>* sink = errors != nullptr ? errors : &local;
  const size_t before = sink->size();
  QuadcopterTaskConfig config = ConfigFromSpec(spec, sink);
  const QuadcopterModel task_model = ModelFromSpec(spec, model, sink);
  if (sink->size() != before) return nullptr;
  return std::make_unique<QuadcopterEnv>(task_model, config, options);
}

}  // namespace rewardc::sim
