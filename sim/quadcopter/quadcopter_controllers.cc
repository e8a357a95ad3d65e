#include "sim/quadcopter/quadcopter_controllers.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace rewardc::sim {
namespace {

struct NamedPolicy {
  const char* name;
  ScriptedPolicy policy;
};

constexpr NamedPolicy kPolicies[] = {
    {"scripted:hover", &HoverPolicy},
    {"scripted:zero", &ZeroPolicy},
};

void Cross(const double a[3], const double b[3], double out[3]) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

double Norm(const double a[3]) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

// Scales v[0..dim) down so that its norm is at most limit.
void LimitNorm(double* v, int dim, double limit) {
  double sq = 0.0;
  for (int k = 0; k < dim; ++k) sq += v[k] * v[k];
  if (sq > limit * limit) {
    const double s = limit / std::sqrt(sq);
    for (int k = 0; k < dim; ++k) v[k] *= s;
  }
}

// One env: state in, four actions out.
void HoverOne(const QuadcopterEnv& env, const HoverControllerGains& g, int i, float* action) {
  const QuadcopterModel& m = env.model();
  const QuadcopterTaskConfig& config = env.config();
  const double* p = &env.pos()[i * 3];
  const double* r = &env.rot()[i * 9];  // row-major: r[row * 3 + col]
  const double* v = &env.linvel()[i * 3];
  const double* w = &env.angvel()[i * 3];
  const double* tp = &env.target_pos()[i * 3];
  const double* tv = &env.target_vel()[i * 3];

  // outer loop: desired velocity
  double v_des[3];  // (3) m/s
  if (config.goal == QuadcopterGoal::kTrackVelocity) {
    v_des[0] = tv[0];
    v_des[1] = tv[1];
    v_des[2] = tv[2] + g.pos_gain * (tp[2] - p[2]);
  } else {
    for (int k = 0; k < 3; ++k) v_des[k] = g.pos_gain * (tp[k] - p[k]);
    LimitNorm(v_des, 2, g.max_speed_xy);
  }
  v_des[2] = std::clamp(v_des[2], -g.max_speed_z, g.max_speed_z);

  // middle loop: desired acceleration, with gravity and the known drag
  // compensated (the wind is not known to the controller)
  const double drag_per_mass = m.linear_drag / m.mass;
  double a_des[3];  // (3) m/s^2
  for (int k = 0; k < 3; ++k) a_des[k] = g.vel_gain * (v_des[k] - v[k]) + drag_per_mass * v[k];
  a_des[2] = std::clamp(a_des[2] + m.gravity, 0.3 * m.gravity, 1.6 * m.gravity);
  LimitNorm(a_des, 2, std::tan(g.max_tilt) * a_des[2]);

  // thrust along the current body z axis; the desired body z along a_des
  const double z_body[3] = {r[2], r[5], r[8]};
  const double total_thrust =
      std::max(0.0, m.mass * (a_des[0] * z_body[0] + a_des[1] * z_body[1] + a_des[2] * z_body[2]));
  const double a_norm = Norm(a_des);
  const double z_des[3] = {a_des[0] / a_norm, a_des[1] / a_norm, a_des[2] / a_norm};
  // desired attitude with heading along world x (yaw 0)
  const double heading[3] = {1.0, 0.0, 0.0};
  double y_des[3];
  Cross(z_des, heading, y_des);
  const double y_norm = Norm(y_des);
  for (double& c : y_des) c /= y_norm;
  double x_des[3];
  Cross(y_des, z_des, x_des);
  const double rd[9] = {x_des[0], y_des[0], z_des[0],  // row-major desired rotation
                        x_des[1], y_des[1], z_des[1],  //
                        x_des[2], y_des[2], z_des[2]};

  // inner loop: attitude error e_R = vee(Rd^T R - R^T Rd) / 2 (body frame)
  double e[9];  // (3 x 3) Rd^T R - R^T Rd, skew-symmetric
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      double rd_t_r = 0.0;
      double r_t_rd = 0.0;
      for (int k = 0; k < 3; ++k) {
        rd_t_r += rd[k * 3 + a] * r[k * 3 + b];
        r_t_rd += r[k * 3 + a] * rd[k * 3 + b];
      }
      e[a * 3 + b] = rd_t_r - r_t_rd;
    }
  }
  const double e_rot[3] = {0.5 * e[2 * 3 + 1], 0.5 * e[0 * 3 + 2], 0.5 * e[1 * 3 + 0]};
  // body rates: R^T w
  double w_body[3];
  for (int a = 0; a < 3; ++a)
    w_body[a] = r[0 * 3 + a] * w[0] + r[1 * 3 + a] * w[1] + r[2 * 3 + a] * w[2];
  const double inertia[3] = {m.inertia_xx, m.inertia_yy, m.inertia_zz};
  double torque[3];  // (3) body frame, N m
  for (int k = 0; k < 3; ++k) {
    torque[k] = inertia[k] * (-g.att_gain * e_rot[k] - g.rate_gain * w_body[k]);
  }

  // mixing, then thrust -> command -> action
  double thrust[4];  // (4) N
  MixInverse(m, total_thrust, torque, thrust);
  const double max_thrust = m.max_rotor_thrust();
  for (int k = 0; k < 4; ++k) {
    const double command = std::clamp(thrust[k] / max_thrust, 0.0, 1.0);
    action[k] = static_cast<float>(2.0 * command - 1.0);
  }
}

}  // namespace

void ZeroPolicy(const QuadcopterEnv& env, std::span<float> actions) {
  assert(actions.size() == static_cast<size_t>(env.num_envs()) * kQuadcopterActDim);
  (void)env;
  std::fill(actions.begin(), actions.end(), 0.0f);
}

void HoverPolicy(const QuadcopterEnv& env, std::span<float> actions) {
  HoverPolicyWithGains(env, HoverControllerGains{}, actions);
}

void HoverPolicyWithGains(const QuadcopterEnv& env, const HoverControllerGains& gains,
                          std::span<float> actions) {
  assert(actions.size() == static_cast<size_t>(env.num_envs()) * kQuadcopterActDim);
  for (int i = 0; i < env.num_envs(); ++i) {
    HoverOne(env, gains, i, actions.data() + i * kQuadcopterActDim);
  }
}

ScriptedPolicy FindScriptedPolicy(std::string_view name) {
  for (const NamedPolicy& p : kPolicies) {
    if (name == p.name) return p.policy;
  }
  return nullptr;
}

std::vector<std::string> ScriptedPolicyNames() {
  std::vector<std::string> names;
  for (const NamedPolicy& p : kPolicies) names.emplace_back(p.name);
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace rewardc::sim
