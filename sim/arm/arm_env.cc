#include "sim/arm/arm_env.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

#include "sim/arm/arm_controllers.h"

namespace rewardc::sim::arm {
namespace {

constexpr int kMaxContactsPerGeom = 4;
constexpr int kMaxContacts = 32;

int PolicyObsDim(ArmScene scene) { return scene == ArmScene::kTable ? 29 : 23; }

// Clamps an action to [-1, 1]; NaN becomes 0 (the target stays).
double ClampAction(float a) {
  if (!(a == a)) return 0.0;
  return std::clamp(static_cast<double>(a), -1.0, 1.0);
}

float Clip(double x) {
  if (!(x == x)) return 0.0f;
  return static_cast<float>(std::clamp(x, -kObsClip, kObsClip));
}

// Rotation matrix (row-major 3 x 3) to a unit quaternion (w, x, y, z), w >= 0.
void ToQuaternion(const std::array<double, 9>& r, double q[4]) {
  const double trace = r[0] + r[4] + r[8];
  if (trace > 0.0) {
    const double s = 2.0 * std::sqrt(1.0 + trace);
    q[0] = 0.25 * s;
    q[1] = (r[7] - r[5]) / s;
    q[2] = (r[2] - r[6]) / s;
    q[3] = (r[3] - r[1]) / s;
  } else if (r[0] > r[4] && r[0] > r[8]) {
    const double s = 2.0 * std::sqrt(1.0 + r[0] - r[4] - r[8]);
    q[0] = (r[7] - r[5]) / s;
    q[1] = 0.25 * s;
    q[2] = (r[1] + r[3]) / s;
    q[3] = (r[2] + r[6]) / s;
  } else if (r[4] > r[8]) {
    const double s = 2.0 * std::sqrt(1.0 + r[4] - r[0] - r[8]);
    q[0] = (r[2] - r[6]) / s;
    q[1] = (r[1] + r[3]) / s;
    q[2] = 0.25 * s;
    q[3] = (r[5] + r[7]) / s;
  } else {
    const double s = 2.0 * std::sqrt(1.0 + r[8] - r[0] - r[4]);
    q[0] = (r[3] - r[1]) / s;
    q[1] = (r[2] + r[6]) / s;
    q[2] = (r[5] + r[7]) / s;
    q[3] = 0.25 * s;
  }
  if (q[0] < 0.0) {
    for (int k = 0; k < 4; ++k) q[k] = -q[k];
  }
}

// The rotation vector of b * a^T (the turn from a to b), in the world frame.
void RotationVector(const std::array<double, 9>& a, const std::array<double, 9>& b, double w[3]) {
  double d[9];  // b a^T
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      d[i * 3 + j] =
          b[i * 3] * a[j * 3] + b[i * 3 + 1] * a[j * 3 + 1] + b[i * 3 + 2] * a[j * 3 + 2];
    }
  }
  const double c = std::clamp(0.5 * (d[0] + d[4] + d[8] - 1.0), -1.0, 1.0);
  const double angle = std::acos(c);
  const double s = std::sin(angle);
  // angle / (2 sin angle), which tends to 1/2 for small turns
  const double f = s > 1e-9 ? 0.5 * angle / s : 0.5;
  w[0] = f * (d[7] - d[5]);
  w[1] = f * (d[2] - d[6]);
  w[2] = f * (d[3] - d[1]);
}

}  // namespace

// One env's ODE objects: its world, the ball and the scene's geometry.
struct ArmEnv::World {
  World(const ArmModel& model, const ArmTaskConfig& config) : scene(world.id(), model, config) {
    dWorldSetGravity(world.id(), 0, 0, -model.gravity);
    // A ball that sinks into a surface between two steps is pushed out no
    // faster than this, so that deep penetration does not become a bounce.
    dWorldSetContactMaxCorrectingVel(world.id(), kMaxCorrectingVel);
    dWorldSetContactSurfaceLayer(world.id(), kSurfaceLayer);
    ball = dBodyCreate(world.id());
    dMass mass;
    dMassSetSphereTotal(&mass, config.ball_mass, config.ball_radius);
    dBodySetMass(ball, &mass);
    ball_geom = dCreateSphere(nullptr, config.ball_radius);
    dGeomSetBody(ball_geom, ball);
    contacts = dJointGroupCreate(0);
  }
  ~World() {
    dJointGroupDestroy(contacts);
    dGeomDestroy(ball_geom);
  }

  OdeWorld world;  // first: destroyed last, with its bodies
  SceneGeoms scene;
  dBodyID ball = nullptr;
  dGeomID ball_geom = nullptr;
  dJointGroupID contacts = nullptr;
};

ArmEnv::ArmEnv(const ArmModel& model, const ArmTaskConfig& config, const ArmEnvOptions& options)
    : BatchEnv({.num_envs = options.num_envs,
                .num_threads = options.num_threads,
                .obs_dim = PolicyObsDim(config.scene),
                .act_dim = kArmActDim,
                .control_dt = config.control_dt(),
                .max_episode_steps = config.max_episode_steps()}),
      model_(model),
      config_(config),
      mount_(ToolMount(model, config)) {
  assert(config_.substeps >= 1 && "at least one physics step per control step");
  for (const std::string& name : config_.observables) {
    const int dim = ArmObservableDim(name);
    assert(dim > 0 && "every configured observable is one the env can fill");
    const int offset = AddObservable(name, dim);
    if (name == "ball_pos") off_ball_pos_ = offset;
    if (name == "ball_vel") off_ball_vel_ = offset;
    if (name == "ball_angvel") off_ball_angvel_ = offset;
    if (name == "container_pos" || name == "tray_pos") off_tool_pos_ = offset;
    if (name == "container_rot" || name == "tray_rot") off_tool_rot_ = offset;
    if (name == "gripper_pos") off_gripper_pos_ = offset;
    if (name == "hole_pos") off_hole_pos_ = offset;
    if (name == "joint_pos") off_joint_pos_ = offset;
    if (name == "joint_vel") off_joint_vel_ = offset;
    if (name == "actions") off_actions_ = offset;
    if (name == "ball_start_pos") off_ball_start_pos_ = offset;
  }
  AllocateObservables();

  const int n = num_envs();
  worlds_.resize(n);
  for (int i = 0; i < n; ++i) worlds_[i] = std::make_unique<World>(model_, config_);
  for (auto* v : {&q_, &qd_, &target_, &start_q_, &last_action_}) v->assign(n * kArmJoints, 0.0);
  for (auto* v : {&ball_pos_, &ball_vel_, &ball_angvel_, &ball_start_pos_}) v->assign(n * 3, 0.0);
  blocked_joint_steps_.assign(n, 0);
  touched_ground_.assign(n, 0);
  poses_.resize(n);
  tool_frames_.resize(n);
  Reset(0);
}

ArmEnv::~ArmEnv() {
  StopWorkers();  // no worker touches a world past this point
  worlds_.clear();
}

std::vector<std::string> ArmEnv::ScriptedPolicyNames() const {
  return arm::ScriptedPolicyNames(config_.scene);
}

bool ArmEnv::ScriptedActions(std::string_view name, std::span<float> actions) const {
  return RunScripted(FindScriptedPolicy(name, config_.scene), *this, actions);
}

void ArmEnv::ResetEnv(int i) {
  base::Rng& gen = rng(i);
  // every draw happens in every task, so the streams line up across tasks
  double* q = &q_[i * kArmJoints];
  for (int j = 0; j < kArmJoints; ++j) {
    const double noise = gen.Uniform(-config_.start_q_noise, config_.start_q_noise);
    q[j] = std::clamp(config_.start_q[j] + noise, model_.q_min[j], model_.q_max[j]);
    qd_[i * kArmJoints + j] = 0.0;
    target_[i * kArmJoints + j] = q[j];
    start_q_[i * kArmJoints + j] = q[j];
    last_action_[i * kArmJoints + j] = 0.0;
  }
  double ball[3], ball_vel[3];  // (3) m, (3) m/s
  DrawPoint(gen, config_.ball_start_x, config_.ball_start_y, config_.ball_start_z, ball);
  DrawPoint(gen, config_.ball_start_vx, config_.ball_start_vy, config_.ball_start_vz, ball_vel);
  std::copy_n(ball, 3, &ball_start_pos_[i * 3]);
  touched_ground_[i] = 0;

  World& w = *worlds_[i];
  JointVector qv;
  std::copy_n(q, kArmJoints, qv.begin());
  ForwardKinematics(model_, config_.base_pos, qv, &poses_[i]);
  tool_frames_[i] = poses_[i].tcp * mount_;
  PlaceTool(i, tool_frames_[i], tool_frames_[i], config_.physics_dt());

  const dQuaternion identity = {1, 0, 0, 0};
  dBodySetPosition(w.ball, ball[0], ball[1], ball[2]);
  dBodySetQuaternion(w.ball, identity);
  dBodySetLinearVel(w.ball, ball_vel[0], ball_vel[1], ball_vel[2]);
  dBodySetAngularVel(w.ball, 0, 0, 0);
  dBodySetForce(w.ball, 0, 0, 0);
  dBodySetTorque(w.ball, 0, 0, 0);
  ReadBallState(i);
  WriteOutputs(i);
}

void ArmEnv::SetBallState(int i, const double pos[3], const double vel[3]) {
  dBodyID ball = worlds_[i]->ball;
  dBodySetPosition(ball, pos[0], pos[1], pos[2]);
  dBodySetLinearVel(ball, vel[0], vel[1], vel[2]);
  dBodySetAngularVel(ball, 0, 0, 0);
  ReadBallState(i);
  WriteOutputs(i);
}

void ArmEnv::PlaceTool(int i, const Frame& from, const Frame& to, double h) {
  dBodyID body = worlds_[i]->scene.tool_body();
  dBodySetPosition(body, from.p[0], from.p[1], from.p[2]);
  dMatrix3 r;
  ToOdeRotation(from.r.data(), r);
  dBodySetRotation(body, r);
  dBodySetLinearVel(body, (to.p[0] - from.p[0]) / h, (to.p[1] - from.p[1]) / h,
                    (to.p[2] - from.p[2]) / h);
  double w[3];
  RotationVector(from.r, to.r, w);
  dBodySetAngularVel(body, w[0] / h, w[1] / h, w[2] / h);
}

void ArmEnv::AddContacts(int i) {
  World& w = *worlds_[i];
  dContactGeom found[kMaxContactsPerGeom];
  int total = 0;
  for (dGeomID other : w.scene.colliders()) {
    const int count =
        dCollide(w.ball_geom, other, kMaxContactsPerGeom, found, sizeof(dContactGeom));
    for (int c = 0; c < count && total < kMaxContacts; ++c, ++total) {
      dContact contact{};
      contact.geom = found[c];
      contact.surface.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM;
      contact.surface.mu = config_.ball_friction;
      contact.surface.soft_erp = kContactErp;
      contact.surface.soft_cfm = kContactCfm;
      if (config_.ball_restitution > 0.0) {
        contact.surface.mode |= dContactBounce;
        contact.surface.bounce = config_.ball_restitution;
        contact.surface.bounce_vel = kBounceThreshold;
      }
      dJointID joint = dJointCreateContact(w.world.id(), w.contacts, &contact);
      dJointAttach(joint, w.ball, dGeomGetBody(other));
    }
  }
}

bool ArmEnv::StepEnv(int i, const float* action) {
  World& w = *worlds_[i];
  double* q = &q_[i * kArmJoints];
  double* qd = &qd_[i * kArmJoints];
  double* target = &target_[i * kArmJoints];
  double* act = &last_action_[i * kArmJoints];

  // the actions move the drive targets, as upstream
  const double dt = config_.control_dt();
  for (int j = 0; j < kArmJoints; ++j) {
    act[j] = ClampAction(action[j]);
    target[j] =
        std::clamp(target[j] + model_.action_scale * dt * act[j], model_.q_min[j], model_.q_max[j]);
  }

  const double h = config_.physics_dt();
  JointVector before, after;
  touched_ground_[i] = 0;
  for (int s = 0; s < config_.substeps; ++s) {
    std::copy_n(q, kArmJoints, before.begin());
    for (int j = 0; j < kArmJoints; ++j) StepJointDrive(model_, j, target[j], h, &q[j], &qd[j]);
    std::copy_n(q, kArmJoints, after.begin());
    ForwardKinematics(model_, config_.base_pos, after, &poses_[i]);
    Frame next = poses_[i].tcp * mount_;
    if (w.scene.Penetration(poses_[i], next, PinchBall(i), &tool_frames_[i]) > kArmSlop) {
      next = Block(i, before, after, h);
    }
    // poses_[i] is where the arm went
    if (config_.terminate_arm_touching_ground && w.scene.TouchesGround(poses_[i], next)) {
      touched_ground_[i] = 1;
    }
    PlaceTool(i, tool_frames_[i], next, h);
    AddContacts(i);
    dWorldStep(w.world.id(), h);
    dJointGroupEmpty(w.contacts);
    tool_frames_[i] = next;
  }

  ReadBallState(i);
  WriteOutputs(i);
  return Failed(i);
}

dGeomID ArmEnv::PinchBall(int i) const {
  // only the gripper meets a ball resting on something static
  return config_.scene == ArmScene::kTable ? worlds_[i]->ball_geom : nullptr;
}

double ArmEnv::Depth(int i, const JointVector& q, dGeomID ball) {
  ForwardKinematics(model_, config_.base_pos, q, &poses_[i]);
  // the tool's motion from where this substep started decides where it met the ball
  return worlds_[i]->scene.Penetration(poses_[i], poses_[i].tcp * mount_, ball, &tool_frames_[i]);
}

Frame ArmEnv::Block(int i, const JointVector& before, const JointVector& after, double h) {
  const dGeomID ball = PinchBall(i);
  // no deeper than the arm already is (a start pose may touch), nor than the slop
  const double allowed = std::max(kArmSlop, Depth(i, before, ball));
  JointVector q = before;
  for (int j = 0; j < kArmJoints; ++j) {
    q[j] = after[j];
    if (after[j] == before[j] || Depth(i, q, ball) <= allowed) continue;
    // the largest fraction of this joint's step that keeps the arm out
    double lo = 0.0, hi = 1.0;
    for (int k = 0; k < kBlockBisections; ++k) {
      const double mid = 0.5 * (lo + hi);
      q[j] = before[j] + mid * (after[j] - before[j]);
      (Depth(i, q, ball) <= allowed ? lo : hi) = mid;
    }
    q[j] = before[j] + lo * (after[j] - before[j]);
    // the joint stops where it was held: its speed is what it moved
    qd_[i * kArmJoints + j] = (q[j] - before[j]) / h;
    q_[i * kArmJoints + j] = q[j];
    ++blocked_joint_steps_[i];
  }
  ForwardKinematics(model_, config_.base_pos, q, &poses_[i]);
  return poses_[i].tcp * mount_;
}

void ArmEnv::ReadBallState(int i) {
  dBodyID ball = worlds_[i]->ball;
  const dReal* p = dBodyGetPosition(ball);
  const dReal* v = dBodyGetLinearVel(ball);
  const dReal* w = dBodyGetAngularVel(ball);
  for (int k = 0; k < 3; ++k) {
    ball_pos_[i * 3 + k] = p[k];
    ball_vel_[i * 3 + k] = v[k];
    ball_angvel_[i * 3 + k] = w[k];
  }
}

bool ArmEnv::Failed(int i) const {
  const double* b = &ball_pos_[i * 3];
  const std::array<double, 3>& t = tool_frames_[i].p;
  const double dx = b[0] - t[0], dy = b[1] - t[1], dz = b[2] - t[2];
  const double distance = std::sqrt(dx * dx + dy * dy + dz * dz);
  // written so that NaN counts as a failure
  return !(b[2] >= config_.terminate_ball_z_below) ||
         !(distance <= config_.terminate_ball_tool_distance_above) || touched_ground_[i] != 0;
}

void ArmEnv::WriteOutputs(int i) {
  const double* q = &q_[i * kArmJoints];
  const double* qd = &qd_[i * kArmJoints];
  const double* b = &ball_pos_[i * 3];
  const double* v = &ball_vel_[i * 3];
  const double* w = &ball_angvel_[i * 3];
  const Frame& tool = tool_frames_[i];
  const std::array<double, 3>& tcp = poses_[i].tcp.p;

  float* o = policy_obs_row(i);
  const bool table = config_.scene == ArmScene::kTable;
  const double vel_scale = table ? 0.01 : 0.1;  // upstream dofVelocityScale
  for (int j = 0; j < kArmJoints; ++j) {
    o[j] = Clip(2.0 * (q[j] - model_.q_min[j]) / (model_.q_max[j] - model_.q_min[j]) - 1.0);
    o[kArmJoints + j] = Clip(qd[j] * vel_scale);
  }
  float* x = o + 2 * kArmJoints;
  if (table) {
    for (int k = 0; k < 3; ++k) {
      x[k] = Clip(v[k]);
      x[3 + k] = Clip(w[k]);
      x[6 + k] = Clip(config_.hole_pos[k] - b[k]);
      x[9 + k] = Clip(b[k]);
      x[12 + k] = Clip(tcp[k] - b[k]);
    }
  } else {
    for (int k = 0; k < 3; ++k) {
      x[k] = Clip(b[k]);
      x[3 + k] = Clip(tool.p[k] - b[k]);
      x[6 + k] = Clip(v[k]);
    }
  }

  // named observables
  auto put = [this, i](int offset, const double* values, int dim) {
    PutObservable(offset, i, values, dim);
  };
  double quat[4];
  ToQuaternion(tool.r, quat);
  put(off_ball_pos_, b, 3);
  put(off_ball_vel_, v, 3);
  put(off_ball_angvel_, w, 3);
  put(off_ball_start_pos_, &ball_start_pos_[i * 3], 3);
  put(off_tool_pos_, tool.p.data(), 3);
  put(off_tool_rot_, quat, 4);
  put(off_gripper_pos_, tcp.data(), 3);
  put(off_hole_pos_, config_.hole_pos.data(), 3);
  put(off_joint_pos_, q, kArmJoints);
  put(off_joint_vel_, qd, kArmJoints);
  put(off_actions_, &last_action_[i * kArmJoints], kArmJoints);
}

std::unique_ptr<ArmEnv> MakeArmEnv(const tasks::TaskSpec& spec, const ArmEnvOptions& options,
                                   std::vector<std::string>* errors, const ArmModel& model) {
  std::vector<std::string> local;
  std::vector<std::string>* sink = errors != nullptr ? errors : &local;
  const size_t before = sink->size();
  ArmTaskConfig config = ConfigFromSpec(spec, sink);
  if (sink->size() != before) return nullptr;
  return std::make_unique<ArmEnv>(model, config, options);
}

}  // namespace rewardc::sim::arm
