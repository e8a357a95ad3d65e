#include "sim/quadruped/quadruped_env.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

#include "sim/quadruped/quadruped_controllers.h"

namespace rewardc::sim::quadruped {
namespace {

using Vec3 = std::array<double, 3>;
using Mat3 = std::array<double, 9>;  // row-major

Vec3 MatVec(const Mat3& r, const Vec3& v) {
  return {r[0] * v[0] + r[1] * v[1] + r[2] * v[2], r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
          r[6] * v[0] + r[7] * v[1] + r[8] * v[2]};
}
Vec3 MatTVec(const Mat3& r, const Vec3& v) {
  return {r[0] * v[0] + r[3] * v[1] + r[6] * v[2], r[1] * v[0] + r[4] * v[1] + r[7] * v[2],
          r[2] * v[0] + r[5] * v[1] + r[8] * v[2]};
}
Mat3 MatMul(const Mat3& a, const Mat3& b) {
  Mat3 c{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      c[i * 3 + j] = a[i * 3] * b[j] + a[i * 3 + 1] * b[3 + j] + a[i * 3 + 2] * b[6 + j];
    }
  }
  return c;
}
Mat3 RotX(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {1, 0, 0, 0, c, -s, 0, s, c};
}
Mat3 RotY(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c, 0, s, 0, 1, 0, -s, 0, c};
}
Vec3 Add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec3 Sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 Scale(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
Vec3 Cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double Dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

Mat3 QuatToMat(const std::array<double, 4>& q) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  return {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
          2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
          2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
}

Mat3 BodyRotation(dBodyID body) {
  const dReal* r = dBodyGetRotation(body);  // 3 x 4, row-major, padded
  return {r[0], r[1], r[2], r[4], r[5], r[6], r[8], r[9], r[10]};
}
Vec3 ToVec(const dReal* v) { return {v[0], v[1], v[2]}; }

// The link data of body b (0 base, then hip, thigh, shank per leg) and its leg
// (-1 for the base).
const LinkData& LinkOf(const QuadrupedModel& m, int b) {
  if (b == 0) return m.base;
  switch ((b - 1) % 3) {
    case 0: return m.hip;
    case 1: return m.thigh;
    default: return m.shank;
  }
}
int LegOf(int b) { return b == 0 ? -1 : (b - 1) / 3; }
int BodyIndex(int leg, int link) { return 1 + leg * 3 + link; }  // link 0 hip, 1 thigh, 2 shank

// Centre of mass of body b in its link frame, mirrored to its leg.
Vec3 LinkCom(const QuadrupedModel& m, int b) {
  const Vec3& com = LinkOf(m, b).com;
  const int leg = LegOf(b);
  return leg < 0 ? com : QuadrupedModel::Mirror(com, leg);
}

// ODE mass of body b, the inertia mirrored to its leg (products of inertia
// change sign with each mirrored axis they involve).
dMass LinkMass(const QuadrupedModel& m, int b) {
  const LinkData& link = LinkOf(m, b);
  const int leg = LegOf(b);
  const double sx = leg < 0 ? 1.0 : kLegSignX[leg];
  const double sy = leg < 0 ? 1.0 : kLegSignY[leg];
  const std::array<double, 6>& in = link.inertia;
  dMass mass;
  dMassSetParameters(&mass, link.mass, 0, 0, 0, in[0], in[1], in[2], sx * sy * in[3], sx * in[4],
                     sy * in[5]);
  return mass;
}

// World position of the centre of leg `leg`'s foot sphere, carried by its shank.
Vec3 FootCentre(const QuadrupedModel& m, dBodyID shank, int leg) {
  Vec3 local = QuadrupedModel::Mirror(m.foot_offset, leg);
  local[2] += m.foot_sphere_lift;
  return Add(ToVec(dBodyGetPosition(shank)),
             MatVec(BodyRotation(shank), Sub(local, LinkCom(m, BodyIndex(leg, 2)))));
}

// Frame of every link for a base pose and joint angles / velocities: origin,
// rotation, and the velocity of the origin and the angular velocity.
struct LinkFrames {
  std::array<Vec3, kNumBodies> origin;
  std::array<Mat3, kNumBodies> rot;
  std::array<Vec3, kNumBodies> vel;
  std::array<Vec3, kNumBodies> angvel;
};

LinkFrames ForwardKinematics(const QuadrupedModel& m, const Vec3& pos, const Mat3& rot,
                             const Vec3& linvel, const Vec3& angvel, const double* q,
                             const double* qd) {
  LinkFrames f;
  f.origin[0] = pos;
  f.rot[0] = rot;
  f.vel[0] = linvel;
  f.angvel[0] = angvel;
  const Vec3 ex = {1, 0, 0}, ey = {0, 1, 0};
  for (int leg = 0; leg < kNumLegs; ++leg) {
    const std::array<Vec3, 3> offsets = {QuadrupedModel::Mirror(m.haa_offset, leg),
                                         QuadrupedModel::Mirror(m.hfe_offset, leg),
                                         QuadrupedModel::Mirror(m.kfe_offset, leg)};
    int parent = 0;
    for (int link = 0; link < 3; ++link) {
      const int b = BodyIndex(leg, link);
      const int j = JointIndex(static_cast<JointKind>(link), leg);
      // the joint sits at the link's origin, fixed in the parent's frame
      f.origin[b] = Add(f.origin[parent], MatVec(f.rot[parent], offsets[link]));
      const Mat3 turn = link == 0 ? RotX(q[j]) : RotY(q[j]);
      f.rot[b] = MatMul(f.rot[parent], turn);
      const Vec3 axis = MatVec(f.rot[parent], link == 0 ? ex : ey);
      f.angvel[b] = Add(f.angvel[parent], Scale(axis, qd[j]));
      f.vel[b] = Add(f.vel[parent], Cross(f.angvel[parent], Sub(f.origin[b], f.origin[parent])));
      parent = b;
    }
  }
  return f;
}

// Error reduction of the joint stops (see Build).
constexpr double kStopErp = 0.9;

// Clamps an action to [-1, 1]; NaN becomes 0 (the default pose).
double ClampAction(float a) {
  if (std::isnan(a)) return 0.0;
  return std::clamp(static_cast<double>(a), -1.0, 1.0);
}

}  // namespace

QuadrupedEnv::QuadrupedEnv(const QuadrupedModel& model, const QuadrupedTaskConfig& config,
                           const QuadrupedEnvOptions& options)
    : BatchEnv({.num_envs = options.num_envs,
                .num_threads = options.num_threads,
                .obs_dim = kObsDim,
                .act_dim = kActDim,
                .control_dt = config.control_dt(),
                .max_episode_steps = config.max_episode_steps()}),
      model_(model),
      config_(config) {
  assert(config_.physics_substeps >= 1 && "at least one physics step per control step");
  for (int j = 0; j < kNumJoints; ++j) {
    default_angles_[j] = model_.DefaultAngle(j);
    limits_[j] = model_.Limits(j);
  }
  // the named observables, in the task's order
  for (const std::string& name : config_.observables) {
    const int dim = ObservableDim(name);
    assert(dim > 0 && "every configured observable is one the env can fill");
    const int offset = AddObservable(name, dim);
    if (name == "robot_pos") off_pos_ = offset;
    if (name == "robot_rot") off_rot_ = offset;
    if (name == "robot_linvel") off_linvel_ = offset;
    if (name == "robot_angvel") off_angvel_ = offset;
    if (name == "actions") off_actions_ = offset;
    if (name == "target_vel") off_target_vel_ = offset;
    if (name == "target_pos") off_target_pos_ = offset;
  }
  AllocateObservables();

  const int n = num_envs();
  robots_.resize(n);
  for (Robot& robot : robots_) Build(robot);
  pos_.assign(n * 3, 0.0);
  quat_.assign(n * 4, 0.0);
  rot_.assign(n * 9, 0.0);
  linvel_.assign(n * 3, 0.0);
  angvel_.assign(n * 3, 0.0);
  joint_pos_.assign(n * kNumJoints, 0.0);
  joint_vel_.assign(n * kNumJoints, 0.0);
  joint_target_.assign(n * kNumJoints, 0.0);
  joint_torque_.assign(n * kNumJoints, 0.0);
  foot_pos_.assign(n * kNumLegs * 3, 0.0);
  target_pos_.assign(n * 3, 0.0);
  target_vel_.assign(n * 3, 0.0);
  last_action_.assign(n * kActDim, 0.0);
  max_penetration_.assign(n, 0.0);
  base_contact_.assign(n, 0);
  diverged_.assign(n, 0);
  Reset(0);
}

QuadrupedEnv::~QuadrupedEnv() {
  StopWorkers();  // no worker touches a world past this point
  for (Robot& robot : robots_) {
    if (robot.contacts != nullptr) dJointGroupDestroy(robot.contacts);
  }
  robots_.clear();  // the worlds destroy their bodies and joints
}

// Builds one robot in its zero pose (every link frame parallel to the base,
// base origin at the world origin). ODE measures hinge angles from the pose
// at which a joint's axis is set, so the zero pose is the joints' zero.
void QuadrupedEnv::Build(Robot& robot) {
  robot.world = std::make_unique<OdeWorld>();
  dWorldID world = robot.world->id();
  dWorldSetGravity(world, 0, 0, -model_.gravity);
  if (model_.solver_iterations > 0) {
    dWorldSetQuickStepNumIterations(world, model_.solver_iterations);
  }
  robot.contacts = dJointGroupCreate(0);

  const std::array<double, kNumJoints> zero{};
  const LinkFrames f = ForwardKinematics(model_, {0, 0, 0}, RotX(0.0), {0, 0, 0}, {0, 0, 0},
                                         zero.data(), zero.data());
  for (int b = 0; b < kNumBodies; ++b) {
    dBodyID body = dBodyCreate(world);
    const dMass mass = LinkMass(model_, b);
    dBodySetMass(body, &mass);
    const Vec3 com = Add(f.origin[b], LinkCom(model_, b));
    dBodySetPosition(body, com[0], com[1], com[2]);
    robot.bodies[b] = body;
  }
  for (int leg = 0; leg < kNumLegs; ++leg) {
    int parent = 0;
    for (int link = 0; link < 3; ++link) {
      const int b = BodyIndex(leg, link);
      const int j = JointIndex(static_cast<JointKind>(link), leg);
      dJointID joint = dJointCreateHinge(world, nullptr);
      // child first: ODE's hinge angle is body 1 relative to body 2
      dJointAttach(joint, robot.bodies[b], robot.bodies[parent]);
      dJointSetHingeAnchor(joint, f.origin[b][0], f.origin[b][1], f.origin[b][2]);
      if (link == 0) {
        dJointSetHingeAxis(joint, 1, 0, 0);
      } else {
        dJointSetHingeAxis(joint, 0, 1, 0);
      }
      dJointSetHingeParam(joint, dParamLoStop, limits_[j][0]);
      dJointSetHingeParam(joint, dParamHiStop, limits_[j][1]);
      dJointSetHingeParam(joint, dParamBounce, 0.0);
      // ODE switches a stop on only once the joint has passed it, so a joint
      // arriving at speed overshoots by up to one step's travel; a high
      // stop ERP pushes it back within the next step or two (the default
      // 0.2 leaves it 0.05-0.1 rad past while a drive pushes into the stop)
      dJointSetHingeParam(joint, dParamStopERP, kStopErp);
      robot.joints[j] = joint;
      parent = b;
    }
  }
}

std::vector<std::string> QuadrupedEnv::ScriptedPolicyNames() const {
  return quadruped::ScriptedPolicyNames();
}

bool QuadrupedEnv::ScriptedActions(std::string_view name, std::span<float> actions) const {
  return RunScripted(FindScriptedPolicy(name), *this, actions);
}

void QuadrupedEnv::Step(std::span<const float> actions) {
  limp_this_step_ = limp_next_step_;
  limp_next_step_ = false;
  BatchEnv::Step(actions);
}

void QuadrupedEnv::ResetEnv(int i) {
  base::Rng& gen = rng(i);
  // the six target draws happen in every task, so streams line up across tasks
  double* tp = &target_pos_[i * 3];
  double* tv = &target_vel_[i * 3];
  DrawPoint(gen, config_.target_x, config_.target_y, config_.target_z, tp);
  DrawPoint(gen, config_.target_vel_x, config_.target_vel_y, config_.target_vel_z, tv);

  // standing in the default pose, level, facing +x, joint velocities jittered
  std::array<double, kNumJoints> qd;
  const double noise = config_.start_joint_velocity_noise;
  for (double& v : qd) v = gen.Uniform(-noise, noise);
  SetState(i, config_.start_pos, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0}, default_angles_, qd);
  std::fill_n(&last_action_[i * kActDim], kActDim, 0.0);
  std::fill_n(&joint_torque_[i * kNumJoints], kNumJoints, 0.0);
  max_penetration_[i] = 0.0;
  base_contact_[i] = 0;
  diverged_[i] = 0;
  ReadState(i);
  WriteOutputs(i);
}

void QuadrupedEnv::SetState(int i, const std::array<double, 3>& pos,
                            const std::array<double, 4>& quat, const std::array<double, 3>& linvel,
                            const std::array<double, 3>& angvel, std::span<const double> joint_pos,
                            std::span<const double> joint_vel) {
  assert(joint_pos.size() == kNumJoints && joint_vel.size() == kNumJoints);
  Robot& robot = robots_[i];
  const LinkFrames f = ForwardKinematics(model_, pos, QuatToMat(quat), linvel, angvel,
                                         joint_pos.data(), joint_vel.data());
  for (int b = 0; b < kNumBodies; ++b) {
    dBodyID body = robot.bodies[b];
    const Vec3 arm = MatVec(f.rot[b], LinkCom(model_, b));
    const Vec3 com = Add(f.origin[b], arm);
    const Vec3 v = Add(f.vel[b], Cross(f.angvel[b], arm));
    dMatrix3 r;
    ToOdeRotation(f.rot[b].data(), r);
    dBodySetPosition(body, com[0], com[1], com[2]);
    dBodySetRotation(body, r);
    dBodySetLinearVel(body, v[0], v[1], v[2]);
    dBodySetAngularVel(body, f.angvel[b][0], f.angvel[b][1], f.angvel[b][2]);
    dBodySetForce(body, 0, 0, 0);
    dBodySetTorque(body, 0, 0, 0);
  }
  std::copy(joint_pos.begin(), joint_pos.end(), &joint_target_[i * kNumJoints]);
  ReadState(i);
}

bool QuadrupedEnv::StepEnv(int i, const float* action) {
  const bool limp = limp_this_step_;
  Robot& robot = robots_[i];
  dWorldID world = robot.world->id();
  double* act = &last_action_[i * kActDim];
  double* target = &joint_target_[i * kNumJoints];
  for (int j = 0; j < kNumJoints; ++j) {
    act[j] = ClampAction(action[j]);
    const double base = config_.action_mode == ActionMode::kOffset ? default_angles_[j] : target[j];
    target[j] = std::clamp(base + config_.action_scale * act[j], limits_[j][0], limits_[j][1]);
  }

  const double h = physics_dt();
  max_penetration_[i] = 0.0;
  base_contact_[i] = 0;
  // (a state set from outside may already be out of bounds)
  if (Diverged(robot)) diverged_[i] = 1;
  for (int s = 0; s < config_.physics_substeps && !diverged_[i]; ++s) {
    ApplyDrives(i, limp);
    AddContacts(i, h);
    if (model_.solver_iterations > 0) {
      dWorldQuickStep(world, h);
    } else {
      dWorldStep(world, h);
    }
    dJointGroupEmpty(robot.contacts);
    // A diverging simulation must stop before ODE meets a non-finite
    // quaternion, which it answers with abort(); the episode then ends.
    diverged_[i] = Diverged(robot) ? 1 : 0;
  }

  ReadState(i);
  WriteOutputs(i);
  return Failed(i);
}

double ApplyExplicitPd(dJointID joint, double target, double q, double qd, double kp, double kd,
                       double tau_max, double v_max) {
  double tau = std::clamp(kp * (target - q) - kd * qd, -tau_max, tau_max);
  // the torque-speed line of the implicit law: kd (+-v_max - qd)
  tau = std::clamp(tau, kd * (-v_max - qd), kd * (v_max - qd));
  dJointAddHingeTorque(joint, tau);
  return tau;
}

double ApplyImplicitPd(dJointID joint, double target, double q, double qd, double kp, double kd,
                       double tau_max, double v_max) {
  // ODE solves a motor row for the force lambda with
  //   J v_next = v* - CFM lambda,   |lambda| <= FMax,
  // (its constraint force mixing, the CFM / h added to the row's diagonal),
  // i.e. lambda = (v* - qd_next) / CFM. With CFM = 1 / kd and
  // v* = (kp / kd)(q* - q) that is kp (q* - q) - kd qd_next: the PD law with
  // the damping taken at the end of the step, stable for any kd. Limiting v*
  // to +-v_max caps the torque at kd (v_max - qd_next): no push at or beyond
  // the speed limit, and below it the torque-speed line of a DC motor whose
  // stall torque is kd v_max.
  const double v_target = std::clamp(kp / kd * (target - q), -v_max, v_max);
  dJointSetHingeParam(joint, dParamVel, v_target);
  dJointSetHingeParam(joint, dParamFMax, tau_max);
  dJointSetHingeParam(joint, dParamCFM, 1.0 / kd);
  return std::clamp(kd * (v_target - qd), -tau_max, tau_max);
}

void QuadrupedEnv::ApplyDrives(int i, bool limp) {
  Robot& robot = robots_[i];
  const double* target = &joint_target_[i * kNumJoints];
  double* torque = &joint_torque_[i * kNumJoints];
  for (int j = 0; j < kNumJoints; ++j) {
    dJointID joint = robot.joints[j];
    if (limp) {
      // no drive torque at all (the motor row's force limit 0 switches it off)
      dJointSetHingeParam(joint, dParamFMax, 0.0);
      torque[j] = 0.0;
      continue;
    }
    const double q = dJointGetHingeAngle(joint);
    const double qd = dJointGetHingeAngleRate(joint);
    torque[j] = model_.drive_mode == DriveMode::kImplicitMotor
                    ? ApplyImplicitPd(joint, target[j], q, qd, model_.kp, model_.kd,
                                      model_.effort_limit, model_.velocity_limit)
                    : ApplyExplicitPd(joint, target[j], q, qd, model_.kp, model_.kd,
                                      model_.effort_limit, model_.velocity_limit);
  }
}

void QuadrupedEnv::AddContacts(int i, double h) {
  Robot& robot = robots_[i];
  dWorldID world = robot.world->id();
  dContact contact{};
  contact.surface.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM;
  contact.surface.mu = model_.friction;
  // a spring-damper contact: ERP = h kp / (h kp + kd), CFM = 1 / (h kp + kd)
  const double denom = h * model_.contact_stiffness + model_.contact_damping;
  contact.surface.soft_erp = h * model_.contact_stiffness / denom;
  contact.surface.soft_cfm = 1.0 / denom;
  contact.geom.normal[0] = 0.0;
  contact.geom.normal[1] = 0.0;
  contact.geom.normal[2] = 1.0;
  auto add = [&](dBodyID body, const Vec3& point, double depth) {
    contact.geom.pos[0] = point[0];
    contact.geom.pos[1] = point[1];
    contact.geom.pos[2] = point[2];
    contact.geom.depth = depth;
    dJointID c = dJointCreateContact(world, robot.contacts, &contact);
    dJointAttach(c, body, nullptr);
  };

  // foot spheres
  for (int leg = 0; leg < kNumLegs; ++leg) {
    dBodyID shank = robot.bodies[BodyIndex(leg, 2)];
    const Vec3 centre = FootCentre(model_, shank, leg);
    const Vec3 lowest = {centre[0], centre[1], centre[2] - model_.foot_radius};
    const double depth = -lowest[2];
    if (depth > 0.0) {
      add(shank, lowest, depth);
      max_penetration_[i] = std::max(max_penetration_[i], depth);
    } else if (config_.speculative_contacts) {
      // A speculative contact for a foot above the ground: ODE's contact
      // row keeps the normal speed at the end of the step at least
      // erp / h * depth + motionN (a negative depth counts as 0), so depth
      // 0 and motionN = -gap / h let the foot approach by at most the gap
      // within the step. While the foot's own motion closes less than the
      // gap the row is slack: no normal force, and no friction (its bound
      // is mu times the normal force). Only a foot that may reach the
      // ground within the step gets one (model_.speculative_speed covers
      // what the drives can add to its speed within the step).
      const double gap = -depth;
      dVector3 v;
      dBodyGetPointVel(shank, lowest[0], lowest[1], lowest[2], v);
      if (gap <= (std::max(0.0, -v[2]) + model_.speculative_speed) * h) {
        contact.surface.mode |= dContactMotionN;
        contact.surface.motionN = -gap / h;
        add(shank, lowest, 0.0);
        contact.surface.mode &= ~dContactMotionN;
        contact.surface.motionN = 0.0;
      }
    }
  }
  // base box corners
  dBodyID base = robot.bodies[0];
  const Vec3 p = ToVec(dBodyGetPosition(base));
  const Mat3 r = BodyRotation(base);
  const Vec3 com = model_.base.com;
  const std::array<double, 3>& half = model_.base_half_size;
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3 local = {(corner & 1 ? half[0] : -half[0]) - com[0],
                        (corner & 2 ? half[1] : -half[1]) - com[1],
                        (corner & 4 ? half[2] : -half[2]) - com[2]};
    const Vec3 point = Add(p, MatVec(r, local));
    if (point[2] < 0.0) {
      add(base, point, -point[2]);
      base_contact_[i] = 1;
    }
  }
}

void QuadrupedEnv::ReadState(int i) {
  const Robot& robot = robots_[i];
  dBodyID base = robot.bodies[0];
  const Mat3 r = BodyRotation(base);
  const Vec3 com = ToVec(dBodyGetPosition(base));
  const Vec3 w = ToVec(dBodyGetAngularVel(base));
  const Vec3 arm = MatVec(r, model_.base.com);
  const Vec3 origin = Sub(com, arm);
  // the velocity of the base origin, not of the base's centre of mass
  const Vec3 v = Sub(ToVec(dBodyGetLinearVel(base)), Cross(w, arm));
  const dReal* q = dBodyGetQuaternion(base);  // ODE order: w, x, y, z
  for (int k = 0; k < 3; ++k) {
    pos_[i * 3 + k] = origin[k];
    linvel_[i * 3 + k] = v[k];
    angvel_[i * 3 + k] = w[k];
  }
  for (int k = 0; k < 9; ++k) rot_[i * 9 + k] = r[k];
  for (int k = 0; k < 4; ++k) quat_[i * 4 + k] = q[k];
  for (int j = 0; j < kNumJoints; ++j) {
    joint_pos_[i * kNumJoints + j] = dJointGetHingeAngle(robot.joints[j]);
    joint_vel_[i * kNumJoints + j] = dJointGetHingeAngleRate(robot.joints[j]);
  }
  for (int leg = 0; leg < kNumLegs; ++leg) {
    const Vec3 centre = FootCentre(model_, robot.bodies[BodyIndex(leg, 2)], leg);
    for (int k = 0; k < 3; ++k) foot_pos_[(i * kNumLegs + leg) * 3 + k] = centre[k];
  }
}

bool QuadrupedEnv::BaseTouchesGround(int i) const { return base_contact_[i] != 0; }

bool QuadrupedEnv::Diverged(const Robot& robot) {
  for (dBodyID body : robot.bodies) {
    const dReal* v = dBodyGetLinearVel(body);
    const dReal* w = dBodyGetAngularVel(body);
    for (int k = 0; k < 3; ++k) {
      // written so that NaN counts as diverged
      if (!(std::abs(v[k]) < kDivergedSpeed && std::abs(w[k]) < kDivergedAngularSpeed)) {
        return true;
      }
    }
  }
  return false;
}

bool QuadrupedEnv::Failed(int i) const {
  bool inside = true;
  for (int k = 0; k < 3; ++k) {
    const double x = pos_[i * 3 + k];
    inside = inside && x >= config_.safe_box_min[k] && x <= config_.safe_box_max[k];
  }
  return diverged_[i] != 0 || BaseTouchesGround(i) || !inside;
}

void QuadrupedEnv::WriteOutputs(int i) {
  const double* p = &pos_[i * 3];
  const double* v = &linvel_[i * 3];
  const double* w = &angvel_[i * 3];
  const double* tp = &target_pos_[i * 3];
  const double* tv = &target_vel_[i * 3];
  Mat3 r;
  std::copy_n(&rot_[i * 9], 9, r.begin());

  // policy observation
  float* o = policy_obs_row(i);
  const Vec3 v_body = MatTVec(r, {v[0], v[1], v[2]});
  const Vec3 w_body = MatTVec(r, {w[0], w[1], w[2]});
  const Vec3 gravity = MatTVec(r, {0.0, 0.0, -1.0});
  for (int k = 0; k < 3; ++k) {
    o[k] = static_cast<float>(v_body[k] * kLinVelObsScale);
    o[3 + k] = static_cast<float>(w_body[k] * kAngVelObsScale);
    o[6 + k] = static_cast<float>(gravity[k]);
  }
  // the heading frame: the base's yaw only
  const double yaw = std::atan2(r[3], r[0]);
  const double c = std::cos(yaw), s = std::sin(yaw);
  auto heading = [c, s](double x, double y, float* out) {
    out[0] = static_cast<float>(c * x + s * y);
    out[1] = static_cast<float>(-s * x + c * y);
  };
  switch (config_.goal) {
    case QuadrupedGoal::kTrackVelocity:
      heading(tv[0] * kLinVelObsScale, tv[1] * kLinVelObsScale, &o[9]);
      o[11] = static_cast<float>(p[1] * kLateralObsScale);
      break;
    case QuadrupedGoal::kRunForward:
      heading(1.0, 0.0, &o[9]);
      o[11] = static_cast<float>(p[1] * kLateralObsScale);
      break;
    case QuadrupedGoal::kReachTarget: {
      const double dx = tp[0] - p[0], dy = tp[1] - p[1];
      heading(dx, dy, &o[9]);
      o[11] = static_cast<float>(std::sqrt(dx * dx + dy * dy));
      break;
    }
  }
  const double* q = &joint_pos_[i * kNumJoints];
  const double* qd = &joint_vel_[i * kNumJoints];
  const double* act = &last_action_[i * kActDim];
  for (int j = 0; j < kNumJoints; ++j) {
    o[12 + j] = static_cast<float>(q[j] - default_angles_[j]);
    o[24 + j] = static_cast<float>(qd[j] * kJointVelObsScale);
    o[36 + j] = static_cast<float>(act[j]);
  }

  // named observables
  auto put = [this, i](int offset, const double* values, int dim) {
    PutObservable(offset, i, values, dim);
  };
  put(off_pos_, p, 3);
  put(off_rot_, &quat_[i * 4], 4);
  put(off_linvel_, v, 3);
  put(off_angvel_, w, 3);
  put(off_actions_, act, kActDim);
  put(off_target_vel_, tv, 3);
  put(off_target_pos_, tp, 3);
}

double QuadrupedEnv::MechanicalEnergy(int i) const {
  const Robot& robot = robots_[i];
  double energy = 0.0;
  for (int b = 0; b < kNumBodies; ++b) {
    dBodyID body = robot.bodies[b];
    dMass mass;
    dBodyGetMass(body, &mass);
    const Vec3 v = ToVec(dBodyGetLinearVel(body));
    const Vec3 w_world = ToVec(dBodyGetAngularVel(body));
    const Mat3 r = BodyRotation(body);
    const Vec3 w = MatTVec(r, w_world);  // body frame
    const double* in = mass.I;           // 3 x 4, padded
    const Vec3 iw = {in[0] * w[0] + in[1] * w[1] + in[2] * w[2],
                     in[4] * w[0] + in[5] * w[1] + in[6] * w[2],
                     in[8] * w[0] + in[9] * w[1] + in[10] * w[2]};
    energy += 0.5 * mass.mass * Dot(v, v) + 0.5 * Dot(w, iw) +
              mass.mass * model_.gravity * dBodyGetPosition(body)[2];
  }
  return energy;
}

double QuadrupedEnv::JointSeparation(int i) const {
  double worst = 0.0;
  for (dJointID joint : robots_[i].joints) {
    dVector3 a, b;
    dJointGetHingeAnchor(joint, a);
    dJointGetHingeAnchor2(joint, b);
    worst =
        std::max(worst, std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                                  (a[2] - b[2]) * (a[2] - b[2])));
  }
  return worst;
}

std::unique_ptr<QuadrupedEnv> MakeQuadrupedEnv(const tasks::TaskSpec& spec,
                                               const QuadrupedEnvOptions& options,
                                               std::vector<std::string>* errors,
                                               const QuadrupedModel& model) {
  std::vector<std::string> local;
  std::vector<std::string>* sink = errors != nullptr ? errors : &local;
  const size_t before = sink->size();
  QuadrupedTaskConfig config = ConfigFromSpec(spec, sink, model);
  if (sink->size() != before) return nullptr;
  return std::make_unique<QuadrupedEnv>(model, config, options);
}

}  // namespace rewardc::sim::quadruped
