#include "rl/normalizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "base/rng.h"

namespace rewardc::rl {
namespace {

TEST(NormalizerTest, FirstBatchMergesWithTheUnitPrior) {
  // skrl starts at mean 0, var 1, count 1
  RunningNormalizer norm(1);
  const std::vector<float> x = {1, 2, 3, 4};  // mean 2.5, unbiased var 5/3
  norm.Update(std::span<const float>(x), 4);
  const double delta = 2.5;
  const double total = 5;
  EXPECT_NEAR(norm.mean()[0], delta * 4 / total, 1e-12);
  EXPECT_NEAR(norm.var()[0], (1.0 + 5.0 / 3.0 * 4 + delta * delta * 4 / total) / total, 1e-12);
  EXPECT_DOUBLE_EQ(norm.count(), 5.0);
}

TEST(NormalizerTest, ConvergesToTheDataStatisticsPerComponent) {
  base::Rng rng(3);
  RunningNormalizer norm(2);
  std::vector<float> batch(2 * 100);
  for (int b = 0; b < 200; ++b) {
    for (int j = 0; j < 100; ++j) {
      batch[2 * j] = static_cast<float>(5.0 + 2.0 * rng.Normal());
      batch[2 * j + 1] = static_cast<float>(-1.0 + 0.1 * rng.Normal());
    }
    norm.Update(std::span<const float>(batch), 100);
  }
  EXPECT_NEAR(norm.mean()[0], 5.0, 0.05);
  EXPECT_NEAR(std::sqrt(norm.var()[0]), 2.0, 0.05);
  EXPECT_NEAR(norm.mean()[1], -1.0, 0.01);
  EXPECT_NEAR(std::sqrt(norm.var()[1]), 0.1, 0.01);
}

TEST(NormalizerTest, NormalizeClipsAndDenormalizeInverts) {
  RunningNormalizer norm(1, 1e-8, 5.0);
  norm.SetState({10.0}, {4.0}, 100.0, 1e-8, 5.0);
  std::vector<float> x = {12.0f, 10.0f, 100.0f};
  norm.Normalize(x, 3);
  EXPECT_NEAR(x[0], 1.0f, 1e-6f);
  EXPECT_NEAR(x[1], 0.0f, 1e-6f);
  EXPECT_FLOAT_EQ(x[2], 5.0f);  // clipped
  norm.Denormalize(x, 3);
  EXPECT_NEAR(x[0], 12.0f, 1e-5f);
  EXPECT_NEAR(x[2], 20.0f, 1e-5f);  // the clip is applied on the way back too
  EXPECT_NEAR(norm.Normalize(14.0), 2.0f, 1e-6f);
  EXPECT_NEAR(norm.Denormalize(2.0f), 14.0, 1e-6);
}

TEST(NormalizerTest, SingleSampleBatchesAreIgnored) {
  RunningNormalizer norm(1);
  const std::vector<float> x = {7.0f};
  norm.Update(std::span<const float>(x), 1);
  EXPECT_DOUBLE_EQ(norm.mean()[0], 0.0);
  EXPECT_DOUBLE_EQ(norm.count(), 1.0);
}

}  // namespace
}  // namespace rewardc::rl
