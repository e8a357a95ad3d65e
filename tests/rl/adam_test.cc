#include "rl/adam.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace rewardc::rl {
namespace {

// f(x) = Σ 0.5 a_i (x_i - c_i)²
std::vector<float> Gradient(const std::vector<float>& x, const std::vector<float>& a,
                            const std::vector<float>& c) {
  std::vector<float> g(x.size());
  for (size_t i = 0; i < x.size(); ++i) g[i] = a[i] * (x[i] - c[i]);
  return g;
}

TEST(AdamTest, FirstStepMovesEachCoordinateByTheLearningRate) {
  // with bias correction the first step is lr * g / (|g| + eps): lr against the gradient's sign
  const std::vector<float> a = {1.0f, 10.0f, 0.1f};
  const std::vector<float> c = {1.0f, -2.0f, 3.0f};
  std::vector<float> x = {0.0f, 0.0f, 0.0f};
  Adam adam(3, AdamOptions{.learning_rate = 0.1});
  adam.Step(x, Gradient(x, a, c));
  EXPECT_NEAR(x[0], 0.1f, 1e-6f);
  EXPECT_NEAR(x[1], -0.1f, 1e-6f);
  EXPECT_NEAR(x[2], 0.1f, 1e-6f);
  EXPECT_EQ(adam.steps(), 1);
}

TEST(AdamTest, SecondStepMatchesHandComputedMoments) {
  std::vector<float> x = {0.0f};
  Adam adam(1, AdamOptions{.learning_rate = 0.1});
  adam.Step(x, std::vector<float>{2.0f});  // x = -0.1
  adam.Step(x, std::vector<float>{1.0f});
  // m = 0.9*0.2 + 0.1*1 = 0.28 -> /(1-0.81) ; v = 0.999*0.004 + 0.001*1 -> /(1-0.998001)
  const double m_hat = 0.28 / (1 - 0.81);
  const double v_hat = (0.999 * 0.004 + 0.001) / (1 - 0.999 * 0.999);
  EXPECT_NEAR(x[0], -0.1 - 0.1 * m_hat / (std::sqrt(v_hat) + 1e-8), 1e-5);  // float32 moments
}

TEST(AdamTest, ConvergesOnAQuadratic) {
  const std::vector<float> a = {1.0f, 10.0f, 0.5f};
  const std::vector<float> c = {1.0f, -2.0f, 3.0f};
  std::vector<float> x = {0.0f, 0.0f, 0.0f};
  Adam adam(3, AdamOptions{.learning_rate = 0.05});
  for (int i = 0; i < 2000; ++i) adam.Step(x, Gradient(x, a, c));
  for (size_t i = 0; i < x.size(); ++i) EXPECT_NEAR(x[i], c[i], 1e-2f);
}

}  // namespace
}  // namespace rewardc::rl
