#include "bench/handwritten_rewards.h"

#include <fmt/format.h>

#include <cmath>
#include <functional>
#include <map>
#include <utility>

namespace rewardc::bench {
namespace {

using runtime::ObsBatch;
using runtime::ObsLayout;

// Looks up the observables one reward reads; the first problem is kept.
class FieldFinder {
 public:
  explicit FieldFinder(const ObsLayout& layout) : layout_(layout) {}

  // Index of field `name`, which must have dimension dim; -1 if it does not fit.
  int Need(std::string_view name, int dim) {
    const std::optional<int> field = layout_.Find(name);
    if (!field) {
      Fail(fmt::format("the reward reads `{}`, which the layout does not declare", name));
      return -1;
    }
    const int have = layout_.fields()[*field].dim;
    if (have != dim) {
      Fail(fmt::format("the reward reads `{}` as {} components, the layout has {}", name, dim,
                       have));
      return -1;
    }
    return *field;
  }

  const std::string& error() const { return error_; }

 private:
  void Fail(std::string message) {
    if (error_.empty()) error_ = std::move(message);
  }

  const ObsLayout& layout_;
  std::string error_;
};

// The n values of component k of a field, as a raw pointer for the loops.
const double* Col(const ObsBatch& obs, int field, int k) { return obs.Component(field, k).data(); }

// Shared plumbing: component names, and the choice between a loop that also
// stores the components and one that does not (decided once per batch, so
// the per-env loop has no branch on it).
template <typename Derived>
class ManualReward : public runtime::RewardFunction {
 public:
  explicit ManualReward(std::vector<std::string> names) : names_(std::move(names)) {}

  const std::vector<std::string>& component_names() const override { return names_; }

  void Evaluate(const ObsBatch& obs, std::span<double> rewards,
                std::span<double> components) override {
    const Derived& self = static_cast<const Derived&>(*this);
    if (components.empty()) {
      self.template Run<false>(obs, rewards.data(), nullptr);
    } else {
      self.template Run<true>(obs, rewards.data(), components.data());
    }
  }

 private:
  std::vector<std::string> names_;
};

// ---------------------------------------------------------------------------
// quadcopter/hovering (and, with the forward-speed bonus, wind_field):
//   5/(1+d) + 1[0.8 <= z <= 3] - 0.2 sum|w| - 0.1 (1 - sum|a|/2),  d = |target - pos|
template <bool kWind>
class QuadcopterHoverReward : public ManualReward<QuadcopterHoverReward<kWind>> {
 public:
  QuadcopterHoverReward(FieldFinder& f)
      : ManualReward<QuadcopterHoverReward<kWind>>(
            kWind ? std::vector<std::string>{"distance_reward", "height_reward", "wind_reward",
                                             "angular_penalty", "action_penalty"}
                  : std::vector<std::string>{"distance_reward", "height_reward", "angular_penalty",
                                             "action_penalty"}),
        pos_(f.Need("copter_pos", 3)),
        target_(f.Need("target_pos", 3)),
        angvel_(f.Need("copter_angvels", 3)),
        actions_(f.Need("actions", 4)),
        linvel_(kWind ? f.Need("copter_linvels", 3) : 0) {}

  template <bool kComponents>
  void Run(const ObsBatch& obs, double* __restrict__ rewards,
           double* __restrict__ components) const {
    const int n = obs.size();
    const double *px = Col(obs, pos_, 0), *py = Col(obs, pos_, 1), *pz = Col(obs, pos_, 2);
    const double *tx = Col(obs, target_, 0), *ty = Col(obs, target_, 1), *tz = Col(obs, target_, 2);
    const double *wx = Col(obs, angvel_, 0), *wy = Col(obs, angvel_, 1), *wz = Col(obs, angvel_, 2);
    const double *a0 = Col(obs, actions_, 0), *a1 = Col(obs, actions_, 1),
                 *a2 = Col(obs, actions_, 2), *a3 = Col(obs, actions_, 3);
    const double* vx = kWind ? Col(obs, linvel_, 0) : nullptr;
    for (int e = 0; e < n; ++e) {
      const double dx = tx[e] - px[e], dy = ty[e] - py[e], dz = tz[e] - pz[e];
      const double distance_reward = 5.0 / (1.0 + std::sqrt(dx * dx + dy * dy + dz * dz));
      const double height_reward = (pz[e] >= 0.8 && pz[e] <= 3.0) ? 1.0 : 0.0;
      const double angular_penalty = 0.2 * (std::abs(wx[e]) + std::abs(wy[e]) + std::abs(wz[e]));
      const double action_penalty =
          0.1 *
          (1.0 - (std::abs(a0[e]) + std::abs(a1[e]) + std::abs(a2[e]) + std::abs(a3[e])) / 2.0);
      double total = distance_reward + height_reward;
      double wind_reward = 0.0;
      if constexpr (kWind) {
        wind_reward = vx[e] <= 0.5 ? 1.0 : 0.0;
        total += wind_reward;
      }
      rewards[e] = total - angular_penalty - action_penalty;
      if constexpr (kComponents) {
        double* c = components + e;
        c[0] = distance_reward;
        c[n] = height_reward;
        if constexpr (kWind) {
          c[2 * n] = wind_reward;
          c[3 * n] = -angular_penalty;
          c[4 * n] = -action_penalty;
        } else {
          c[2 * n] = -angular_penalty;
          c[3 * n] = -action_penalty;
        }
      }
    }
  }

 private:
  int pos_, target_, angvel_, actions_, linvel_;
};

// quadcopter/velocity_tracking:
//   3/(1+|v* - v|) + 0.5/(1+|z - 1|) - 0.1 sum|w| - 0.05 (1 - sum|a|/2)
class QuadcopterVelocityReward : public ManualReward<QuadcopterVelocityReward> {
 public:
  explicit QuadcopterVelocityReward(FieldFinder& f)
      : ManualReward({"velocity_reward", "height_reward", "angular_penalty", "action_penalty"}),
        pos_(f.Need("copter_pos", 3)),
        target_vel_(f.Need("target_vel", 3)),
        angvel_(f.Need("copter_angvels", 3)),
        actions_(f.Need("actions", 4)),
        linvel_(f.Need("copter_linvels", 3)) {}

  template <bool kComponents>
  void Run(const ObsBatch& obs, double* __restrict__ rewards,
           double* __restrict__ components) const {
    const int n = obs.size();
    const double* pz = Col(obs, pos_, 2);
    const double *tx = Col(obs, target_vel_, 0), *ty = Col(obs, target_vel_, 1),
                 *tz = Col(obs, target_vel_, 2);
    const double *vx = Col(obs, linvel_, 0), *vy = Col(obs, linvel_, 1), *vz = Col(obs, linvel_, 2);
    const double *wx = Col(obs, angvel_, 0), *wy = Col(obs, angvel_, 1), *wz = Col(obs, angvel_, 2);
    const double *a0 = Col(obs, actions_, 0), *a1 = Col(obs, actions_, 1),
                 *a2 = Col(obs, actions_, 2), *a3 = Col(obs, actions_, 3);
    for (int e = 0; e < n; ++e) {
      const double dx = tx[e] - vx[e], dy = ty[e] - vy[e], dz = tz[e] - vz[e];
      const double velocity_reward = 3.0 / (1.0 + std::sqrt(dx * dx + dy * dy + dz * dz));
      const double height_reward = 0.5 / (1.0 + std::abs(pz[e] - 1.0));
      const double angular_penalty = 0.1 * (std::abs(wx[e]) + std::abs(wy[e]) + std::abs(wz[e]));
      const double action_penalty =
          0.05 *
          (1.0 - (std::abs(a0[e]) + std::abs(a1[e]) + std::abs(a2[e]) + std::abs(a3[e])) / 2.0);
      rewards[e] = velocity_reward + height_reward - angular_penalty - action_penalty;
      if constexpr (kComponents) {
        double* c = components + e;
        c[0] = velocity_reward;
        c[n] = height_reward;
        c[2 * n] = -angular_penalty;
        c[3 * n] = -action_penalty;
      }
    }
  }

 private:
  int pos_, target_vel_, angvel_, actions_, linvel_;
};

// ---------------------------------------------------------------------------
// quadruped/running: 1.5 vx + 0.2 [z >= 0.5] - 0.5 |y| / 2 - 0.1 |yaw rate|
class QuadrupedRunningReward : public ManualReward<QuadrupedRunningReward> {
 public:
  explicit QuadrupedRunningReward(FieldFinder& f)
      : ManualReward({"velocity_reward", "balance_reward", "deviation_penalty", "yaw_penalty"}),
        pos_(f.Need("robot_pos", 3)),
        linvel_(f.Need("robot_linvel", 3)),
        angvel_(f.Need("robot_angvel", 3)) {}

  template <bool kComponents>
  void Run(const ObsBatch& obs, double* __restrict__ rewards,
           double* __restrict__ components) const {
    const int n = obs.size();
    const double *py = Col(obs, pos_, 1), *pz = Col(obs, pos_, 2);
    const double* vx = Col(obs, linvel_, 0);
    const double* wz = Col(obs, angvel_, 2);
    for (int e = 0; e < n; ++e) {
      const double velocity_reward = 1.5 * vx[e];
      const double balance_reward = pz[e] >= 0.5 ? 0.2 : 0.0;
      const double deviation_penalty = 0.5 * std::abs(py[e]) / 2.0;
      const double yaw_penalty = 0.1 * std::abs(wz[e]);
      rewards[e] = velocity_reward + balance_reward - deviation_penalty - yaw_penalty;
      if constexpr (kComponents) {
        double* c = components + e;
        c[0] = velocity_reward;
        c[n] = balance_reward;
        c[2 * n] = -deviation_penalty;
        c[3 * n] = -yaw_penalty;
      }
    }
  }

 private:
  int pos_, linvel_, angvel_;
};

// quadruped/velocity_tracking: 2/(1+|v_xy - v*_xy|) + [z >= 0.5] - 0.1 |q_x|
class QuadrupedVelocityReward : public ManualReward<QuadrupedVelocityReward> {
 public:
  explicit QuadrupedVelocityReward(FieldFinder& f)
      : ManualReward({"velocity_reward", "balance_reward", "rotation_penalty"}),
        pos_(f.Need("robot_pos", 3)),
        rot_(f.Need("robot_rot", 4)),
        linvel_(f.Need("robot_linvel", 3)),
        target_vel_(f.Need("target_vel", 3)) {}

  template <bool kComponents>
  void Run(const ObsBatch& obs, double* __restrict__ rewards,
           double* __restrict__ components) const {
    const int n = obs.size();
    const double* pz = Col(obs, pos_, 2);
    const double* qx = Col(obs, rot_, 1);
    const double *vx = Col(obs, linvel_, 0), *vy = Col(obs, linvel_, 1);
    const double *tx = Col(obs, target_vel_, 0), *ty = Col(obs, target_vel_, 1);
    for (int e = 0; e < n; ++e) {
      const double dx = vx[e] - tx[e], dy = vy[e] - ty[e];
      const double velocity_reward = 2.0 / (1.0 + std::sqrt(dx * dx + dy * dy));
      const double balance_reward = pz[e] >= 0.5 ? 1.0 : 0.0;
      const double rotation_penalty = 0.1 * std::abs(qx[e]);
      rewards[e] = velocity_reward + balance_reward - rotation_penalty;
      if constexpr (kComponents) {
        double* c = components + e;
        c[0] = velocity_reward;
        c[n] = balance_reward;
        c[2 * n] = -rotation_penalty;
      }
    }
  }

 private:
  int pos_, rot_, linvel_, target_vel_;
};

// quadruped/walking_to_target:
//   10/(1+|p_xy - t_xy|) + 2 [z > 0.5] + 0.5/(1+|v|) + 0.1 clip(1 - sum|a|/12, 0, 1)
class QuadrupedWalkingReward : public ManualReward<QuadrupedWalkingReward> {
 public:
  static constexpr int kActDim = 12;  // joint commands of the quadruped

  explicit QuadrupedWalkingReward(FieldFinder& f)
      : ManualReward({"distance_reward", "height_reward", "stability_reward", "action_reward"}),
        pos_(f.Need("robot_pos", 3)),
        linvel_(f.Need("robot_linvel", 3)),
        actions_(f.Need("actions", kActDim)),
        target_(f.Need("target_pos", 3)) {}

  template <bool kComponents>
  void Run(const ObsBatch& obs, double* __restrict__ rewards,
           double* __restrict__ components) const {
    const int n = obs.size();
    const double *px = Col(obs, pos_, 0), *py = Col(obs, pos_, 1), *pz = Col(obs, pos_, 2);
    const double *vx = Col(obs, linvel_, 0), *vy = Col(obs, linvel_, 1), *vz = Col(obs, linvel_, 2);
    const double *tx = Col(obs, target_, 0), *ty = Col(obs, target_, 1);
    const double* actions = obs.Field(actions_).data();  // (12 x n)
    for (int e = 0; e < n; ++e) {
      const double dx = px[e] - tx[e], dy = py[e] - ty[e];
      const double distance_reward = 10.0 / (1.0 + std::sqrt(dx * dx + dy * dy));
      const double height_reward = pz[e] > 0.5 ? 2.0 : 0.0;
      const double speed = std::sqrt(vx[e] * vx[e] + vy[e] * vy[e] + vz[e] * vz[e]);
      const double stability_reward = 0.5 / (1.0 + speed);
      double action_sum = 0.0;
      for (int k = 0; k < kActDim; ++k) action_sum += std::abs(actions[k * n + e]);
      // clip to [0, 1], letting NaN through as numpy's clip does
      double small = 1.0 - action_sum / 12.0;
      small = small < 0.0 ? 0.0 : (small > 1.0 ? 1.0 : small);
      const double action_reward = 0.1 * small;
      rewards[e] = distance_reward + height_reward + stability_reward + action_reward;
      if constexpr (kComponents) {
        double* c = components + e;
        c[0] = distance_reward;
        c[n] = height_reward;
        c[2 * n] = stability_reward;
        c[3 * n] = action_reward;
      }
    }
  }

 private:
  int pos_, linvel_, actions_, target_;
};

// ---------------------------------------------------------------------------
// manipulator/ball_catching: 1/(1+100 d) + 1/(1+100 |v|) + 0.5 [d < 0.03]
class BallCatchingReward : public ManualReward<BallCatchingReward> {
 public:
  explicit BallCatchingReward(FieldFinder& f)
      : ManualReward({"center_reward", "velocity_reward", "caught_reward"}),
        ball_(f.Need("ball_pos", 3)),
        vel_(f.Need("ball_vel", 3)),
        container_(f.Need("container_pos", 3)) {}

  template <bool kComponents>
  void Run(const ObsBatch& obs, double* __restrict__ rewards,
           double* __restrict__ components) const {
    const int n = obs.size();
    const double *bx = Col(obs, ball_, 0), *by = Col(obs, ball_, 1), *bz = Col(obs, ball_, 2);
    const double *vx = Col(obs, vel_, 0), *vy = Col(obs, vel_, 1), *vz = Col(obs, vel_, 2);
    const double *cx = Col(obs, container_, 0), *cy = Col(obs, container_, 1),
                 *cz = Col(obs, container_, 2);
    for (int e = 0; e < n; ++e) {
      const double dx = cx[e] - bx[e], dy = cy[e] - by[e], dz = cz[e] - bz[e];
      const double distance = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double speed = std::sqrt(vx[e] * vx[e] + vy[e] * vy[e] + vz[e] * vz[e]);
      const double center_reward = 1.0 / (1.0 + 100.0 * distance);
      const double velocity_reward = 1.0 / (1.0 + 100.0 * speed);
      const double caught_reward = distance < 0.03 ? 0.5 : 0.0;
      rewards[e] = center_reward + velocity_reward + caught_reward;
      if constexpr (kComponents) {
        double* c = components + e;
        c[0] = center_reward;
        c[n] = velocity_reward;
        c[2 * n] = caught_reward;
      }
    }
  }

 private:
  int ball_, vel_, container_;
};

// manipulator/ball_balancing: 10/(1+d) + 5/(1+|v|) + 1/(1+|q - (1,0,0,0)|) + [z > 0.4]
class BallBalancingReward : public ManualReward<BallBalancingReward> {
 public:
  explicit BallBalancingReward(FieldFinder& f)
      : ManualReward({"center_reward", "velocity_reward", "rotation_reward", "alive_reward"}),
        ball_(f.Need("ball_pos", 3)),
        vel_(f.Need("ball_vel", 3)),
        tray_(f.Need("tray_pos", 3)),
        rot_(f.Need("tray_rot", 4)) {}

  template <bool kComponents>
  void Run(const ObsBatch& obs, double* __restrict__ rewards,
           double* __restrict__ components) const {
    const int n = obs.size();
    const double *bx = Col(obs, ball_, 0), *by = Col(obs, ball_, 1), *bz = Col(obs, ball_, 2);
    const double *vx = Col(obs, vel_, 0), *vy = Col(obs, vel_, 1), *vz = Col(obs, vel_, 2);
    const double *tx = Col(obs, tray_, 0), *ty = Col(obs, tray_, 1), *tz = Col(obs, tray_, 2);
    const double *qw = Col(obs, rot_, 0), *qx = Col(obs, rot_, 1), *qy = Col(obs, rot_, 2),
                 *qz = Col(obs, rot_, 3);
    for (int e = 0; e < n; ++e) {
      const double dx = tx[e] - bx[e], dy = ty[e] - by[e], dz = tz[e] - bz[e];
      const double center_reward = 10.0 / (1.0 + std::sqrt(dx * dx + dy * dy + dz * dz));
      const double speed = std::sqrt(vx[e] * vx[e] + vy[e] * vy[e] + vz[e] * vz[e]);
      const double velocity_reward = 5.0 / (1.0 + speed);
      const double dw = qw[e] - 1.0;
      const double rotation_difference =
          std::sqrt(dw * dw + qx[e] * qx[e] + qy[e] * qy[e] + qz[e] * qz[e]);
      const double rotation_reward = 1.0 / (1.0 + rotation_difference);
      const double alive_reward = bz[e] > 0.4 ? 1.0 : 0.0;
      rewards[e] = center_reward + velocity_reward + rotation_reward + alive_reward;
      if constexpr (kComponents) {
        double* c = components + e;
        c[0] = center_reward;
        c[n] = velocity_reward;
        c[2 * n] = rotation_reward;
        c[3 * n] = alive_reward;
      }
    }
  }

 private:
  int ball_, vel_, tray_, rot_;
};

// manipulator/ball_pushing: 10 (1 - tanh(3 d_xy)) (withheld past the hole)
//   + 100 [d_xy < 0.1 and z < 0.38]
class BallPushingReward : public ManualReward<BallPushingReward> {
 public:
  explicit BallPushingReward(FieldFinder& f)
      : ManualReward({"distance_reward", "hole_bonus"}),
        ball_(f.Need("ball_pos", 3)),
        hole_(f.Need("hole_pos", 3)) {}

  template <bool kComponents>
  void Run(const ObsBatch& obs, double* __restrict__ rewards,
           double* __restrict__ components) const {
    const int n = obs.size();
    const double *bx = Col(obs, ball_, 0), *by = Col(obs, ball_, 1), *bz = Col(obs, ball_, 2);
    const double *hx = Col(obs, hole_, 0), *hy = Col(obs, hole_, 1);
    for (int e = 0; e < n; ++e) {
      const double dx = hx[e] - bx[e], dy = hy[e] - by[e];
      const double distance_xy = std::sqrt(dx * dx + dy * dy);
      const double closeness = bx[e] > hx[e] ? 0.0 : 1.0 - std::tanh(3.0 * distance_xy);
      const double in_hole = (distance_xy < 0.1 && bz[e] < 0.38) ? 1.0 : 0.0;
      const double distance_reward = 10.0 * closeness;
      const double hole_bonus = 100.0 * in_hole;
      rewards[e] = distance_reward + hole_bonus;
      if constexpr (kComponents) {
        components[e] = distance_reward;
        components[n + e] = hole_bonus;
      }
    }
  }

 private:
  int ball_, hole_;
};

// ---------------------------------------------------------------------------
using Factory = std::function<std::unique_ptr<runtime::RewardFunction>(FieldFinder&)>;

template <typename T>
Factory Make() {
  return [](FieldFinder& f) { return std::make_unique<T>(f); };
}

const std::map<std::string, Factory, std::less<>>& Registry() {
  static const auto* registry = new std::map<std::string, Factory, std::less<>>{
      {"manipulator/ball_balancing", Make<BallBalancingReward>()},
      {"manipulator/ball_catching", Make<BallCatchingReward>()},
      {"manipulator/ball_pushing", Make<BallPushingReward>()},
      {"quadcopter/hovering", Make<QuadcopterHoverReward<false>>()},
      {"quadcopter/velocity_tracking", Make<QuadcopterVelocityReward>()},
      {"quadcopter/wind_field", Make<QuadcopterHoverReward<true>>()},
      {"quadruped/running", Make<QuadrupedRunningReward>()},
      {"quadruped/velocity_tracking", Make<QuadrupedVelocityReward>()},
      {"quadruped/walking_to_target", Make<QuadrupedWalkingReward>()},
  };
  return *registry;
}

}  // namespace

base::Expected<std::unique_ptr<runtime::RewardFunction>> MakeHandwrittenReward(
    std::string_view task_id, const runtime::ObsLayout& layout) {
  const auto& registry = Registry();
  const auto it = registry.find(task_id);
  if (it == registry.end()) {
    return base::Unexpected(fmt::format("no hand-written reward for task `{}`", task_id));
  }
  FieldFinder finder(layout);
  std::unique_ptr<runtime::RewardFunction> reward = it->second(finder);
  if (!finder.error().empty()) return base::Unexpected(finder.error());
  return reward;
}

std::vector<std::string> HandwrittenRewardTaskIds() {
  std::vector<std::string> ids;
  for (const auto& [id, factory] : Registry()) ids.push_back(id);
  return ids;
}

}  // namespace rewardc::bench
