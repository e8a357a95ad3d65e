// The rewriter: unchanged parameters give the text back byte for byte; changed
// ones rewrite only their literals, and the result compiles to the same
// program with the new constants.
#include <gtest/gtest.h>

#include <random>

#include "compiler/compile.h"
#include "compiler/rewrite.h"
#include "tests/compiler/test_util.h"

namespace rewardc::compiler::rewrite_test {
namespace {

const char* kReward =
    "import numpy as np  # a comment that must survive\n"
    "\n"
    "def reward_function(copter_pos, target_pos, copter_angvels):\n"
    "    W_POS = 5.0   # weight\n"
    "    d = np.linalg.norm(copter_pos - target_pos)\n"
    "    spin = 0.2 * np.sum(np.abs(copter_angvels))\n"
    "    bonus = 1 if d < 0.25 else 0\n"
    "    return W_POS / (1.0 + d) + bonus - spin\n";

Compiled Build(const std::string& text) {
  return Compile("r.py", text, testing::Task("quadcopter/hovering"));
}

std::vector<double> Rewards(runtime::Program& p, const runtime::ObsLayout& layout, uint32_t seed) {
  runtime::ObsBatch obs(&layout, 64);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-3, 3);
  for (double& x : obs.data()) x = u(rng);
  std::vector<double> r(64), c(p.components.size() * 64);
  p.Evaluate(obs, r, c);
  return r;
}

TEST(Rewrite, UnchangedTextIsIdentical) {
  Compiled c = Build(kReward);
  ASSERT_TRUE(c.program) << testing::Rendered(c.front_end);
  EXPECT_EQ(RewriteParams(*c.front_end.source, c.program->params), kReward);
  // also for every shipped manual reward
  for (const std::string& id : tasks::ListTaskIds()) {
    const std::string text = testing::ReadFile(tasks::TasksDir() / (id + "_manual.py"));
    Compiled m = Compile(id, text, testing::Task(id));
    ASSERT_TRUE(m.program) << id << "\n" << testing::Rendered(m.front_end);
    EXPECT_EQ(RewriteParams(*m.front_end.source, m.program->params), text) << id;
  }
}

TEST(Rewrite, ChangedLiteralsOnly) {
  Compiled c = Build(kReward);
  ASSERT_TRUE(c.program);
  runtime::Program& p = *c.program;
  const int w = p.FindParam("W_POS");
  ASSERT_GE(w, 0);
  p.SetParam(w, 2.5);
  int spin = -1, bonus = -1;
  for (size_t i = 0; i < p.params.size(); ++i) {
    if (p.params[i].original == 0.2) spin = static_cast<int>(i);
    if (p.params[i].original == 1 && p.params[i].is_int) bonus = static_cast<int>(i);
  }
  ASSERT_GE(spin, 0);
  ASSERT_GE(bonus, 0);
  p.SetParam(spin, -0.05);
  p.SetParam(bonus, 3);
  const std::string text = RewriteParams(*c.front_end.source, p.params);
  EXPECT_NE(text.find("W_POS = 2.5   # weight"), std::string::npos) << text;
  EXPECT_NE(text.find("spin = (-0.05) * np.sum"), std::string::npos) << text;
  EXPECT_NE(text.find("bonus = 3 if d < 0.25 else 0"), std::string::npos) << text;
  EXPECT_NE(text.find("# a comment that must survive"), std::string::npos);

  // the rewritten text compiles to a program that computes what the tuned one does
  Compiled again = Build(text);
  ASSERT_TRUE(again.program) << testing::Rendered(again.front_end);
  EXPECT_EQ(again.program->varying_code.size(), p.varying_code.size());
  EXPECT_EQ(Rewards(p, c.layout, 7), Rewards(*again.program, again.layout, 7));
}

TEST(Rewrite, FormatLiteral) {
  EXPECT_EQ(FormatLiteral(2.0, false), "2.0");
  EXPECT_EQ(FormatLiteral(2.0, true), "2");
  EXPECT_EQ(FormatLiteral(0.1, false), "0.1");
  EXPECT_EQ(FormatLiteral(1e-6, false), "1e-06");
  EXPECT_EQ(FormatLiteral(-3.5, false), "(-3.5)");
  EXPECT_EQ(FormatLiteral(2.5, true), "2.5");
  EXPECT_EQ(std::stod(FormatLiteral(0.1 + 0.2, false)), 0.1 + 0.2);
}

}  // namespace
}  // namespace rewardc::compiler::rewrite_test
