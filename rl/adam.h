// Adam over a flat parameter vector (torch.optim.Adam's update, without
// weight decay). The learning rate is a field, so a scheduler can change it
// between steps.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace rewardc::rl {

struct AdamOptions {
  double learning_rate = 1e-3;  // step size
  double beta1 = 0.9;           // decay of the first-moment average
  double beta2 = 0.999;         // decay of the second-moment average
  double epsilon = 1e-8;        // added to sqrt(second moment)
};

class Adam {
 public:
  Adam() = default;
  Adam(size_t num_params, const AdamOptions& options);

  // params -= lr * m_hat / (sqrt(v_hat) + eps), with bias-corrected moments.
  void Step(std::span<float> params, std::span<const float> grads);

  double learning_rate() const { return options_.learning_rate; }
  void set_learning_rate(double lr) { options_.learning_rate = lr; }
  int64_t steps() const { return t_; }

 private:
  AdamOptions options_;
  std::vector<float> m_;  // (num_params) first moment
  std::vector<float> v_;  // (num_params) second moment
  int64_t t_ = 0;
};

}  // namespace rewardc::rl
