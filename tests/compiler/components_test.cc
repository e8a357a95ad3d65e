// Reward components (compiler/components.cc through compiler::Compile): the
// names and signs of the terms of a returned sum, and their values, which
// must add up (with their signs) to the total.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "compiler/compile.h"
#include "tests/compiler/test_util.h"

namespace rewardc::compiler::components_test {
namespace {

struct Components {
  std::vector<std::string> names;  // "-name" when subtracted
  double total = 0;
  double signed_sum = 0;  // sum of the components, each with its sign
};

// Compiles text for quadcopter/hovering and evaluates it on one env with
// copter_pos = (1, 2, 3), target_pos = (0.5, -1, 2), everything else 0.25.
Components Evaluated(const std::string& text) {
  const tasks::TaskSpec& task = testing::Task("quadcopter/hovering");
  Compiled c = Compile("components.py", text, task);
  EXPECT_NE(c.program, nullptr) << testing::Rendered(c.front_end);
  Components out;
  if (c.program == nullptr) return out;
  runtime::ObsBatch obs(&c.layout, 1);
  for (double& x : obs.data()) x = 0.25;
  const std::vector<double> pos = {1, 2, 3}, target = {0.5, -1, 2};
  obs.SetEnv(*c.layout.Find("copter_pos"), 0, pos);
  obs.SetEnv(*c.layout.Find("target_pos"), 0, target);
  const size_t k = c.program->components.size();
  std::vector<double> total(1), comps(k);
  c.program->Evaluate(obs, total, comps);
  out.total = total[0];
  for (size_t i = 0; i < k; ++i) {
    const runtime::Output& o = c.program->components[i];
    out.names.push_back((o.negated ? "-" : "") + o.name);
    out.signed_sum += o.negated ? -comps[i] : comps[i];
  }
  return out;
}

using Names = std::vector<std::string>;

TEST(Components, NamedTermsOfABareSum) {
  const Components c = Evaluated(
      "import numpy as np\n"
      "def reward_function(copter_pos, target_pos):\n"
      "    distance = np.linalg.norm(copter_pos - target_pos)\n"
      "    height = copter_pos[2]\n"
      "    return -distance + 0.5 * height - 0.1 * copter_pos[0]\n");
  EXPECT_EQ(c.names, (Names{"-distance", "0.5 * height", "-0.1 * copter_pos[0]"}));
  EXPECT_NEAR(c.signed_sum, c.total, 1e-12);
}

TEST(Components, AReassignedVariableIsATermWithItsEarlierValue) {
  // `distance = -distance` reads the earlier distance: the term is that value, subtracted
  const Components c = Evaluated(
      "import numpy as np\n"
      "def reward_function(copter_pos, target_pos):\n"
      "    distance = np.linalg.norm(copter_pos - target_pos)\n"
      "    distance = -distance\n"
      "    height = copter_pos[2]\n"
      "    return distance + 0.5 * height\n");
  EXPECT_EQ(c.names, (Names{"-distance", "0.5 * height"}));
  EXPECT_NEAR(c.signed_sum, c.total, 1e-12);
  EXPECT_NEAR(c.total, -std::sqrt(0.25 + 9 + 1) + 1.5, 1e-12);
}

TEST(Components, ALoopAccumulatorSplitsIntoItsLastStepAndTheRest) {
  const Components c = Evaluated(
      "def reward_function(copter_pos, target_pos):\n"
      "    s = 0.0\n"
      "    for i in range(3):\n"
      "        s = s + copter_pos[i] * target_pos[i]\n"
      "    return s\n");
  EXPECT_EQ(c.names, (Names{"s", "copter_pos[i] * target_pos[i]"}));
  EXPECT_NEAR(c.signed_sum, c.total, 1e-12);
  EXPECT_NEAR(c.total, 0.5 - 2 + 6, 1e-12);
}

TEST(Components, RepeatedNamesAreNumbered) {
  const Components c = Evaluated(
      "def reward_function(copter_pos, target_pos):\n"
      "    h = copter_pos[2]\n"
      "    return h + h - copter_pos[0]\n");
  EXPECT_EQ(c.names, (Names{"h", "h #2", "-copter_pos[0]"}));
  EXPECT_NEAR(c.signed_sum, c.total, 1e-12);
}

TEST(Components, ADictNamesThemAndASingleTermHasNone) {
  const Components d = Evaluated(
      "def reward_function(copter_pos, target_pos):\n"
      "    a = copter_pos[0]\n"
      "    return a * 2.0, {'double': a * 2.0, 'height': copter_pos[2]}\n");
  EXPECT_EQ(d.names, (Names{"double", "height"}));
  const Components one = Evaluated(
      "def reward_function(copter_pos, target_pos):\n"
      "    return copter_pos[0] * 2.0 + 1.0\n");
  EXPECT_TRUE(one.names.empty()) << "a constant offset is not a component, one term is the total";
}

}  // namespace
}  // namespace rewardc::compiler::components_test
