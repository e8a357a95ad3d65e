#include "rl/gae.h"

#include <gtest/gtest.h>

#include <vector>

namespace rewardc::rl {
namespace {

// Three steps of two envs. Env 0 times out after step 1 (bootstraps from the
// final value 10); env 1 fails at step 1 (no bootstrap). γ = 0.5, λ = 0.5.
TEST(GaeTest, HandComputedWithTruncationAndTermination) {
  const std::vector<float> rewards = {1, 1, 2, 2, 3, 3};  // [t * 2 + e]
  const std::vector<float> values = {4, 4, 6, 6, 8, 8};
  const std::vector<uint8_t> terminated = {0, 0, 0, 1, 0, 0};
  const std::vector<uint8_t> truncated = {0, 0, 1, 0, 0, 0};
  const std::vector<float> final_values = {0, 0, 10, 99, 0, 0};  // 99 must be ignored
  const std::vector<float> last_values = {20, 30};
  std::vector<float> adv(6), ret(6);
  ComputeGae(GaeInputs{.steps = 3,
                       .envs = 2,
                       .gamma = 0.5f,
                       .lambda = 0.5f,
                       .rewards = rewards,
                       .values = values,
                       .terminated = terminated,
                       .truncated = truncated,
                       .final_values = final_values,
                       .last_values = last_values},
             adv, ret);
  // t = 2: delta = 3 + 0.5 * last - 8
  EXPECT_FLOAT_EQ(adv[4], 3 + 0.5f * 20 - 8);  // 5
  EXPECT_FLOAT_EQ(adv[5], 3 + 0.5f * 30 - 8);  // 10
  // t = 1: env 0 truncated, bootstraps from 10, chain cut
  EXPECT_FLOAT_EQ(adv[2], 2 + 0.5f * 10 - 6);  // 1
  // env 1 terminated: no bootstrap, chain cut
  EXPECT_FLOAT_EQ(adv[3], 2 - 6.0f);  // -4
  // t = 0: continue into t = 1 with γλ = 0.25
  EXPECT_FLOAT_EQ(adv[0], (1 + 0.5f * 6 - 4) + 0.25f * adv[2]);  // 0.25
  EXPECT_FLOAT_EQ(adv[1], (1 + 0.5f * 6 - 4) + 0.25f * adv[3]);  // -1
  for (int i = 0; i < 6; ++i) EXPECT_FLOAT_EQ(ret[i], adv[i] + values[i]);
}

TEST(GaeTest, LambdaOneGivesDiscountedReturns) {
  // one env, no episode end: returns are the discounted sums bootstrapped at the end
  const std::vector<float> rewards = {1, 2, 3};
  const std::vector<float> values = {0.5f, -1, 2};
  const std::vector<uint8_t> none = {0, 0, 0};
  const std::vector<float> zeros = {0, 0, 0};
  const std::vector<float> last = {4};
  std::vector<float> adv(3), ret(3);
  ComputeGae(GaeInputs{.steps = 3,
                       .envs = 1,
                       .gamma = 0.9f,
                       .lambda = 1.0f,
                       .rewards = rewards,
                       .values = values,
                       .terminated = none,
                       .truncated = none,
                       .final_values = zeros,
                       .last_values = last},
             adv, ret);
  EXPECT_NEAR(ret[2], 3 + 0.9 * 4, 1e-5);
  EXPECT_NEAR(ret[1], 2 + 0.9 * ret[2], 1e-5);
  EXPECT_NEAR(ret[0], 1 + 0.9 * ret[1], 1e-5);
}

}  // namespace
}  // namespace rewardc::rl
