#include "sim/arm/arm_controllers.h"

#include <algorithm>
#include <cmath>

namespace rewardc::sim::arm {
namespace {

struct NamedPolicy {
  const char* name;
  ScriptedPolicy policy;
  bool table_only;
};

constexpr NamedPolicy kPolicies[] = {
    {"scripted:hold", &HoldPolicy, false},
    {"scripted:push", &PushPolicy, true},
    {"scripted:zero", &ZeroPolicy, false},
};

// The action that moves a drive target from `target` to `want` in one
// control step, as far as |a| <= 1 allows.
float ActionToward(const ArmEnv& env, double target, double want) {
  const double per_step = env.model().action_scale * env.config().control_dt();
  return static_cast<float>(std::clamp((want - target) / per_step, -1.0, 1.0));
}

std::array<double, 3> Cross(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

// Scales v[0..3) down so that its norm is at most limit.
void LimitNorm(double* v, double limit) {
  const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (n > limit) {
    for (int k = 0; k < 3; ++k) v[k] *= limit / n;
  }
}

// Solves the 6 x 6 system a x = b in place (Gaussian elimination with
// partial pivoting; a is symmetric positive definite here).
void Solve6(double a[36], double b[6]) {
  for (int c = 0; c < 6; ++c) {
    int pivot = c;
    for (int r = c + 1; r < 6; ++r) {
      if (std::abs(a[r * 6 + c]) > std::abs(a[pivot * 6 + c])) pivot = r;
    }
    if (pivot != c) {
      for (int k = 0; k < 6; ++k) std::swap(a[c * 6 + k], a[pivot * 6 + k]);
      std::swap(b[c], b[pivot]);
    }
    for (int r = c + 1; r < 6; ++r) {
      const double f = a[r * 6 + c] / a[c * 6 + c];
      for (int k = c; k < 6; ++k) a[r * 6 + k] -= f * a[c * 6 + k];
      b[r] -= f * b[c];
    }
  }
  for (int c = 5; c >= 0; --c) {
    for (int k = c + 1; k < 6; ++k) b[c] -= a[c * 6 + k] * b[k];
    b[c] /= a[c * 6 + c];
  }
}

void PushOne(const ArmEnv& env, const PushControllerGains& g, int i, float* action) {
  const ArmModel& model = env.model();
  const ArmTaskConfig& config = env.config();
  const ArmPose& pose = env.pose(i);
  const double* q = &env.q()[i * kArmJoints];
  const double* target = &env.target()[i * kArmJoints];
  const double* b = &env.ball_pos()[i * 3];
  const double r = config.ball_radius;

  // once the ball has left the table top, keep still
  if (b[2] < config.table_top_z + 0.5 * r) {
    for (int j = 0; j < kArmJoints; ++j) action[j] = 0.0f;
    return;
  }

  // the push direction: from the ball to the hole's centre, in the plane
  double u[2] = {config.hole_pos[0] - b[0], config.hole_pos[1] - b[1]};
  const double un = std::hypot(u[0], u[1]);
  u[0] /= un;
  u[1] /= un;
  const std::array<double, 3>& p = pose.tcp.p;
  const double rel[2] = {p[0] - b[0], p[1] - b[1]};
  const double along = rel[0] * u[0] + rel[1] * u[1];
  const double lateral = u[0] * rel[1] - u[1] * rel[0];

  // the fingertips' height while pushing: the TCP a little below the ball's centre
  const double push_z = config.table_top_z + 0.8 * r;
  const double safe_z = config.table_top_z + 2.0 * r + g.clearance;
  const double behind = r + g.approach_gap;
  double goal[3];
  double speed = g.move_speed;
  if (along < -(r + 0.005) && std::abs(lateral) < 0.02 && p[2] < push_z + 0.03) {
    // pushing: through the ball towards the hole
    goal[0] = b[0] + u[0] * g.push_through;
    goal[1] = b[1] + u[1] * g.push_through;
    goal[2] = push_z;
    speed = g.push_speed;
  } else if (along < -(r + 0.02) && std::abs(lateral) < 0.03) {
    // behind the ball: come down
    goal[0] = b[0] - u[0] * behind;
    goal[1] = b[1] - u[1] * behind;
    goal[2] = push_z;
  } else if (p[2] < safe_z - 0.03 && std::hypot(rel[0], rel[1]) < r + 0.1) {
    // low and near the ball, not behind it: rise first
    goal[0] = p[0];
    goal[1] = p[1];
    goal[2] = safe_z;
  } else {
    // go above the point behind the ball
    goal[0] = b[0] - u[0] * behind;
    goal[1] = b[1] - u[1] * behind;
    goal[2] = safe_z;
  }

  double twist[6];  // (6) linear then angular velocity of the TCP
  for (int k = 0; k < 3; ++k) twist[k] = g.position_gain * (goal[k] - p[k]);
  LimitNorm(twist, speed);
  // desired orientation: fingers down (TCP z = -z), the hand's width across
  // the push (TCP y perpendicular to u), so TCP x = -u
  const std::array<double, 3> want[3] = {{-u[0], -u[1], 0.0}, {-u[1], u[0], 0.0}, {0.0, 0.0, -1.0}};
  double e_rot[3] = {0.0, 0.0, 0.0};
  for (int c = 0; c < 3; ++c) {
    const std::array<double, 3> e = Cross(pose.tcp.Axis(c), want[c]);
    for (int k = 0; k < 3; ++k) e_rot[k] += 0.5 * e[k];
  }
  for (int k = 0; k < 3; ++k) twist[3 + k] = g.orientation_gain * e_rot[k];
  LimitNorm(twist + 3, 1.5);

  // joint rates by damped least squares: qd = J^T (J J^T + lambda^2 I)^-1 twist
  std::array<double, 6 * kArmJoints> jac;
  TcpJacobian(pose, &jac);
  double a[36];
  for (int r1 = 0; r1 < 6; ++r1) {
    for (int r2 = 0; r2 < 6; ++r2) {
      double s = 0.0;
      for (int j = 0; j < kArmJoints; ++j) s += jac[r1 * kArmJoints + j] * jac[r2 * kArmJoints + j];
      a[r1 * 6 + r2] = s + (r1 == r2 ? g.damping * g.damping : 0.0);
    }
  }
  Solve6(a, twist);
  double rate[kArmJoints];
  double scale = 1.0;
  for (int j = 0; j < kArmJoints; ++j) {
    rate[j] = 0.0;
    for (int k = 0; k < 6; ++k) rate[j] += jac[k * kArmJoints + j] * twist[k];
    scale = std::min(scale, 0.8 * model.qd_max[j] / std::max(std::abs(rate[j]), 1e-12));
  }
  // a drive running at rate qd lags its target by qd kd / kp: lead by that much
  const double lead = model.drive_kd / model.drive_kp + config.control_dt();
  for (int j = 0; j < kArmJoints; ++j) {
    action[j] = ActionToward(env, target[j], q[j] + scale * rate[j] * lead);
  }
}

}  // namespace

void ZeroPolicy(const ArmEnv& /*env*/, std::span<float> actions) {
  std::fill(actions.begin(), actions.end(), 0.0f);
}

void HoldPolicy(const ArmEnv& env, std::span<float> actions) {
  for (int i = 0; i < env.num_envs(); ++i) {
    for (int j = 0; j < kArmJoints; ++j) {
      const int k = i * kArmJoints + j;
      actions[k] = ActionToward(env, env.target()[k], env.start_q()[k]);
    }
  }
}

void PushPolicy(const ArmEnv& env, std::span<float> actions) {
  PushPolicyWithGains(env, PushControllerGains{}, actions);
}

void PushPolicyWithGains(const ArmEnv& env, const PushControllerGains& gains,
                         std::span<float> actions) {
  for (int i = 0; i < env.num_envs(); ++i) PushOne(env, gains, i, &actions[i * kArmJoints]);
}

ScriptedPolicy FindScriptedPolicy(std::string_view name, ArmScene scene) {
  for (const NamedPolicy& p : kPolicies) {
    if (name == p.name && (!p.table_only || scene == ArmScene::kTable)) return p.policy;
  }
  return nullptr;
}

std::vector<std::string> ScriptedPolicyNames(ArmScene scene) {
  std::vector<std::string> names;
  for (const NamedPolicy& p : kPolicies) {
    if (!p.table_only || scene == ArmScene::kTable) names.emplace_back(p.name);
  }
  return names;
}

}  // namespace rewardc::sim::arm
