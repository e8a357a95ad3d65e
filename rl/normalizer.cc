#include "rl/normalizer.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

namespace rewardc::rl {

RunningNormalizer::RunningNormalizer(int dim, double epsilon, double clip)
    : mean_(dim, 0.0), var_(dim, 1.0), count_(1.0), epsilon_(epsilon), clip_(clip) {
  RefreshScale();
}

void RunningNormalizer::SetState(std::vector<double> mean, std::vector<double> var, double count,
                                 double epsilon, double clip) {
  assert(mean.size() == var.size() && "one variance per mean");
  mean_ = std::move(mean);
  var_ = std::move(var);
  count_ = count;
  epsilon_ = epsilon;
  clip_ = clip;
  RefreshScale();
}

void RunningNormalizer::RefreshScale() {
  const size_t d = mean_.size();
  mean_f_.resize(d);
  inv_std_f_.resize(d);
  std_f_.resize(d);
  for (size_t i = 0; i < d; ++i) {
    mean_f_[i] = static_cast<float>(mean_[i]);
    std_f_[i] = static_cast<float>(std::sqrt(var_[i]));
    inv_std_f_[i] = static_cast<float>(1.0 / (std::sqrt(var_[i]) + epsilon_));
  }
}

template <typename T>
void RunningNormalizer::UpdateImpl(std::span<const T> x, int n) {
  const int d = dim();
  assert(static_cast<int>(x.size()) == d * n && "n columns of dim values");
  if (n < 2) return;  // an unbiased variance needs two samples
  for (int i = 0; i < d; ++i) {
    double sum = 0.0;
    for (int j = 0; j < n; ++j) sum += x[static_cast<size_t>(j) * d + i];
    const double batch_mean = sum / n;
    double sq = 0.0;
    for (int j = 0; j < n; ++j) {
      const double dev = x[static_cast<size_t>(j) * d + i] - batch_mean;
      sq += dev * dev;
    }
    const double batch_var = sq / (n - 1);
    // merge (mean_, var_, count_) with (batch_mean, batch_var, n)
    const double delta = batch_mean - mean_[i];
    const double total = count_ + n;
    const double m2 = var_[i] * count_ + batch_var * n + delta * delta * count_ * n / total;
    mean_[i] += delta * n / total;
    var_[i] = m2 / total;
  }
  count_ += n;
  RefreshScale();
}

void RunningNormalizer::Update(std::span<const float> x, int n) { UpdateImpl(x, n); }
void RunningNormalizer::Update(std::span<const double> x, int n) { UpdateImpl(x, n); }

void RunningNormalizer::Normalize(std::span<float> x, int n) const {
  const int d = dim();
  const float clip = static_cast<float>(clip_);
  for (int j = 0; j < n; ++j) {
    float* col = x.data() + static_cast<size_t>(j) * d;
    for (int i = 0; i < d; ++i) {
      col[i] = std::clamp((col[i] - mean_f_[i]) * inv_std_f_[i], -clip, clip);
    }
  }
}

void RunningNormalizer::Denormalize(std::span<float> x, int n) const {
  const int d = dim();
  const float clip = static_cast<float>(clip_);
  for (int j = 0; j < n; ++j) {
    float* col = x.data() + static_cast<size_t>(j) * d;
    for (int i = 0; i < d; ++i) col[i] = std_f_[i] * std::clamp(col[i], -clip, clip) + mean_f_[i];
  }
}

float RunningNormalizer::Normalize(double x) const {
  assert(dim() == 1 && "scalar normaliser");
  const double z = (x - mean_[0]) / (std::sqrt(var_[0]) + epsilon_);
  return static_cast<float>(std::clamp(z, -clip_, clip_));
}

double RunningNormalizer::Denormalize(float x) const {
  assert(dim() == 1 && "scalar normaliser");
  return std::sqrt(var_[0]) * std::clamp(static_cast<double>(x), -clip_, clip_) + mean_[0];
}

}  // namespace rewardc::rl
