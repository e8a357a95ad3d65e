#include "rl/adam.h"

#include <cassert>
#include <cmath>

namespace rewardc::rl {

Adam::Adam(size_t num_params, const AdamOptions& options)
    : options_(options), m_(num_params, 0.0f), v_(num_params, 0.0f) {}

void Adam::Step(std::span<float> params, std::span<const float> grads) {
  assert(params.size() == m_.size() && grads.size() == m_.size() && "one moment per parameter");
  ++t_;
  const float b1 = static_cast<float>(options_.beta1);
  const float b2 = static_cast<float>(options_.beta2);
  const double correction1 = 1.0 - std::pow(options_.beta1, static_cast<double>(t_));
  const double correction2 = 1.0 - std::pow(options_.beta2, static_cast<double>(t_));
  // torch folds the corrections into the step size and the denominator
  const float step_size = static_cast<float>(options_.learning_rate / correction1);
  const float inv_sqrt_c2 = static_cast<float>(1.0 / std::sqrt(correction2));
  const float eps = static_cast<float>(options_.epsilon);
  const size_t n = params.size();
  for (size_t i = 0; i < n; ++i) {
    const float g = grads[i];
    m_[i] = b1 * m_[i] + (1.0f - b1) * g;
    v_[i] = b2 * v_[i] + (1.0f - b2) * g * g;
    params[i] -= step_size * m_[i] / (std::sqrt(v_[i]) * inv_sqrt_c2 + eps);
  }
}

}  // namespace rewardc::rl
