// What lowering records about each literal for the tuner: the observable
// components a threshold or bound is compared with, and which literals are
// factors of the same product (runtime::Param::compared_with, ::product).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "compiler/compile.h"
#include "tests/compiler/test_util.h"

namespace rewardc::compiler::param_context_test {
namespace {

const char* kReward =
    "import numpy as np\n"
    "\n"
    "def reward_function(copter_pos, target_pos, copter_angvels, actions):\n"
    "    d = np.linalg.norm(target_pos - copter_pos)\n"
    "    near = 2.0 * np.exp(-d / 0.5)\n"
    "    z = copter_pos[2]\n"
    "    band = 1.0 if 0.8 <= z <= 3.0 else 0.0\n"
    "    close = 1.0 if d < 0.25 else 0.0\n"
    "    capped = np.clip(copter_angvels[0], -4.0, 4.0)\n"
    "    effort = 0.1 * np.sum(np.abs(actions)) / 2.0\n"
    "    spin = -0.3 * np.sum(np.abs(copter_angvels)) * 3.0\n"
    "    return near + band + close + capped - effort + spin\n";

const runtime::Param& At(const runtime::Program& p, int line, int column) {
  for (const runtime::Param& q : p.params) {
    if (q.line == line && q.column == column) return q;
  }
  ADD_FAILURE() << "no literal at " << line << ":" << column;
  static const runtime::Param none;
  return none;
}

TEST(ParamContext, ThresholdsKnowWhatTheyAreComparedWith) {
  Compiled c = Compile("r.py", kReward, testing::Task("quadcopter/hovering"));
  ASSERT_TRUE(c.program) << testing::Rendered(c.front_end);
  const runtime::Program& p = *c.program;
  const std::vector<std::string> z = {"copter_pos[2]"};
  EXPECT_EQ(At(p, 7, 19).compared_with, z);  // 0.8 <= z
  EXPECT_EQ(At(p, 7, 31).compared_with, z);  // z <= 3.0
  // d reads both positions
  const std::vector<std::string> d = {"copter_pos[0]", "copter_pos[1]", "copter_pos[2]",
                                      "target_pos[0]", "target_pos[1]", "target_pos[2]"};
  EXPECT_EQ(At(p, 8, 24).compared_with, d);  // d < 0.25
  // clip bounds, one of them negated
  const std::vector<std::string> w = {"copter_angvels[0]"};
  EXPECT_EQ(At(p, 9, 42).compared_with, w);
  EXPECT_EQ(At(p, 9, 47).compared_with, w);
  // weights and the values of a conditional are compared with nothing
  EXPECT_TRUE(At(p, 5, 12).compared_with.empty());
  EXPECT_TRUE(At(p, 7, 12).compared_with.empty());
}

TEST(ParamContext, FactorsOfOneProductShareAnId) {
  Compiled c = Compile("r.py", kReward, testing::Task("quadcopter/hovering"));
  ASSERT_TRUE(c.program) << testing::Rendered(c.front_end);
  const runtime::Program& p = *c.program;
  const runtime::Param& near = At(p, 5, 12);         // 2.0 * exp(...)
  const runtime::Param& temperature = At(p, 5, 30);  // d / 0.5 inside the exp
  const runtime::Param& effort = At(p, 10, 14);      // 0.1 * ... / 2.0
  const runtime::Param& mean = At(p, 10, 46);
  const runtime::Param& spin = At(p, 11, 13);  // -0.3 * ... * 3.0
  const runtime::Param& spin2 = At(p, 11, 52);
  for (const runtime::Param* q : {&near, &temperature, &effort, &mean, &spin, &spin2})
    EXPECT_GE(q->product, 0) << q->name;
  EXPECT_EQ(effort.product, mean.product);
  EXPECT_EQ(spin.product, spin2.product);  // through the negation
  // an exp stands between the weight and the temperature: two products
  EXPECT_NE(near.product, temperature.product);
  EXPECT_NE(effort.product, spin.product);
  EXPECT_NE(near.product, effort.product);
  // thresholds and offsets are no factors
  EXPECT_EQ(At(p, 7, 19).product, -1);
}

TEST(ParamContext, ALiteralReadTwiceIsNoSingleFactor) {
  const char* reward =
      "import numpy as np\n"
      "\n"
      "def reward_function(copter_pos, target_pos):\n"
      "    w = 0.5\n"
      "    d = np.linalg.norm(target_pos - copter_pos)\n"
      "    return w * d + w * copter_pos[2] * 4.0\n";
  Compiled c = Compile("r.py", reward, testing::Task("quadcopter/hovering"));
  ASSERT_TRUE(c.program) << testing::Rendered(c.front_end);
  const runtime::Param& w = At(*c.program, 4, 9);
  const runtime::Param& four = At(*c.program, 6, 40);
  EXPECT_EQ(w.product, -1);  // scales two terms
  EXPECT_GE(four.product, 0);
}

}  // namespace
}  // namespace rewardc::compiler::param_context_test
