// Running mean / variance normalisation, as skrl's RunningStandardScaler.
//
// Consumes: batches of vectors (dim x n, one column per sample). Produces:
// (x - mean) / (sqrt(var) + eps) clamped to ±clip, and the inverse map. The
// statistics start at mean 0, variance 1, count 1 (skrl's choice: the first
// batches are pulled gently towards the prior) and merge batches with the
// parallel-variance formula, in float64.
#pragma once

#include <span>
#include <vector>

namespace rewardc::rl {

class RunningNormalizer {
 public:
  RunningNormalizer() = default;
  explicit RunningNormalizer(int dim, double epsilon = 1e-8, double clip = 5.0);

  int dim() const { return static_cast<int>(mean_.size()); }
  // Merges a batch of n samples stored as columns: x[j * dim + i] is
  // component i of sample j. The batch variance is unbiased, as torch.var.
  void Update(std::span<const float> x, int n);
  void Update(std::span<const double> x, int n);
  // In place: x[j * dim + i] for n samples.
  void Normalize(std::span<float> x, int n) const;
  void Denormalize(std::span<float> x, int n) const;
  // One value (dim must be 1).
  float Normalize(double x) const;
  double Denormalize(float x) const;

  const std::vector<double>& mean() const { return mean_; }
  const std::vector<double>& var() const { return var_; }
  double count() const { return count_; }
  double epsilon() const { return epsilon_; }
  double clip() const { return clip_; }
  // Replaces the statistics (policy file loading).
  void SetState(std::vector<double> mean, std::vector<double> var, double count, double epsilon,
                double clip);

 private:
  template <typename T>
  void UpdateImpl(std::span<const T> x, int n);
  void RefreshScale();

  std::vector<double> mean_;      // (dim)
  std::vector<double> var_;       // (dim)
  std::vector<float> mean_f_;     // (dim) float copies used by the float paths
  std::vector<float> inv_std_f_;  // (dim) 1 / (sqrt(var) + eps)
  std::vector<float> std_f_;      // (dim) sqrt(var)
  double count_ = 1.0;
  double epsilon_ = 1e-8;
  double clip_ = 5.0;
};

}  // namespace rewardc::rl
