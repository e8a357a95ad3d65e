#include "tuner/params.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "compiler/compile.h"
#include "compiler/rewrite.h"
#include "tasks/task_spec.h"

namespace rewardc::tuner {
namespace {

// The example reward's layout is what the tests below refer to by position.
constexpr char kReward[] = R"(import numpy as np


def reward_function(copter_pos, target_pos, copter_angvels, actions):
    # distance term
    distance = np.linalg.norm(target_pos - copter_pos)
    distance_reward = 5.0 / (1.0 + distance)
    height = copter_pos[2]
    height_reward = (1.0 if height >= 0.8 else 0.0) * (1.0 if height <= 3.0 else 0.0)
    angular_penalty = 6.0 * np.sum(np.abs(copter_angvels))   # heavy
    zero_term = 0.0 * np.sum(np.abs(actions))
    total = distance_reward + height_reward - angular_penalty + zero_term
    return total, {"d": distance_reward, "h": height_reward, "a": -angular_penalty, "z": zero_term}
)";

tasks::TaskSpec Hovering() {
  tasks::LoadResult r = tasks::LoadTask("quadcopter/hovering");
  EXPECT_TRUE(r.spec.has_value());
  return *r.spec;
}

const runtime::Param* Find(const runtime::Program& p, int line, int column) {
  for (const runtime::Param& q : p.params)
    if (q.line == line && q.column == column) return &q;
  return nullptr;
}

TEST(MakeBounds, LogScaleKeepsTheSign) {
  SelectOptions o;
  TunableParam p = MakeBounds(0.5, o);
  EXPECT_EQ(p.scale, Scale::kLog);
  EXPECT_DOUBLE_EQ(p.lower, 0.05);
  EXPECT_DOUBLE_EQ(p.upper, 5.0);
  EXPECT_DOUBLE_EQ(SearchLower(p), -1.0);
  EXPECT_DOUBLE_EQ(SearchUpper(p), 1.0);
  EXPECT_DOUBLE_EQ(ToSearch(p, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(ToValue(p, 0.0), 0.5);
  EXPECT_DOUBLE_EQ(ToValue(p, 1.0), 5.0);
  EXPECT_DOUBLE_EQ(ToValue(p, -1.0), 0.05);

  TunableParam n = MakeBounds(-2.0, o);
  EXPECT_DOUBLE_EQ(n.lower, -20.0);
  EXPECT_DOUBLE_EQ(n.upper, -0.2);
  EXPECT_LT(SearchLower(n), SearchUpper(n));
  for (double t : {-1.0, -0.3, 0.0, 0.7, 1.0}) EXPECT_LT(ToValue(n, t), 0.0) << t;
  EXPECT_DOUBLE_EQ(ToValue(n, 1.0), -20.0);
}

TEST(MakeBounds, ZeroGetsALinearAbsoluteRange) {
  SelectOptions o;
  o.zero_range = 2.0;
  TunableParam z = MakeBounds(0.0, o);
  EXPECT_EQ(z.scale, Scale::kLinear);
  EXPECT_DOUBLE_EQ(z.lower, -2.0);
  EXPECT_DOUBLE_EQ(z.upper, 2.0);
  EXPECT_DOUBLE_EQ(ToValue(z, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(ToValue(z, -1.5), -1.5);
  EXPECT_DOUBLE_EQ(ToValue(z, 5.0), 2.0);  // clamped into the box
}

TEST(MakeBounds, ValuesAreRoundedToFourDigits) {
  TunableParam p = MakeBounds(0.3, SelectOptions{});
  const double v = ToValue(p, 0.123456);
  EXPECT_EQ(v, RoundSignificant(v, 4));
  EXPECT_EQ(RoundSignificant(1.23456, 4), 1.235);
  EXPECT_EQ(RoundSignificant(-0.000123456, 2), -0.00012);
}

TEST(PromptNumbers, ReadsTheTaskText) {
  const std::vector<double> n = PromptNumbers(Hovering().prompt);
  auto has = [&](double v) {
    for (double x : n)
      if (std::fabs(x - v) < 1e-12) return true;
    return false;
  };
  EXPECT_TRUE(has(0.8));
  EXPECT_TRUE(has(3.0));
  EXPECT_TRUE(has(2.0));
  EXPECT_TRUE(has(28));
  EXPECT_FALSE(has(6.0));
}

TEST(SelectParams, WeightsByDefaultWithoutPromptConstants) {
  const tasks::TaskSpec task = Hovering();
  compiler::Compiled c = compiler::Compile("r.py", kReward, task);
  ASSERT_TRUE(c.program);
  std::vector<TunableParam> sel;
  ASSERT_EQ(SelectParams(c.program->params, task, SelectOptions{}, &sel), "");
  // 5.0 and 6.0 are weights; 0.0 * (...) is a zero weight; 0.8 and 3.0 are thresholds
  std::vector<double> values;
  for (const TunableParam& p : sel) {
    EXPECT_EQ(p.role, "weight");
    values.push_back(p.original);
  }
  EXPECT_NE(std::find(values.begin(), values.end(), 5.0), values.end());
  EXPECT_NE(std::find(values.begin(), values.end(), 6.0), values.end());
  for (double v : values) {
    EXPECT_NE(v, 0.8);
    EXPECT_NE(v, 3.0);
  }
  // the zero weight (prompt numbers include 0, from "(0, 0, 1)") is excluded by the rule
  EXPECT_EQ(std::find(values.begin(), values.end(), 0.0), values.end());
}

TEST(SelectParams, ThresholdsExcludeThePromptsHeightBand) {
  const tasks::TaskSpec task = Hovering();
  compiler::Compiled c = compiler::Compile("r.py", kReward, task);
  ASSERT_TRUE(c.program);
  SelectOptions o;
  o.roles = {"threshold"};
  std::vector<TunableParam> sel;
  EXPECT_NE(SelectParams(c.program->params, task, o, &sel), "");  // 0.8 and 3.0 are all there is
  EXPECT_TRUE(sel.empty());
  o.exclude_prompt_constants = false;
  ASSERT_EQ(SelectParams(c.program->params, task, o, &sel), "");
  EXPECT_EQ(sel.size(), 2u);
}

TEST(SelectParams, ExplicitByPositionAndName) {
  const tasks::TaskSpec task = Hovering();
  compiler::Compiled c = compiler::Compile("r.py", kReward, task);
  ASSERT_TRUE(c.program);
  const runtime::Param* band = Find(*c.program, 9, 39);  // 0.8, fixed by the prompt
  ASSERT_NE(band, nullptr) << compiler::DumpProgram(*c.program, *c.front_end.source);
  const runtime::Param* spin = Find(*c.program, 10, 23);  // 6.0
  ASSERT_NE(spin, nullptr);
  SelectOptions o;
  o.explicit_params = {"9:39", spin->name};
  std::vector<TunableParam> sel;
  ASSERT_EQ(SelectParams(c.program->params, task, o, &sel), "");
  ASSERT_EQ(sel.size(), 2u);
  EXPECT_EQ(sel[0].original, 0.8);  // listed explicitly, so tuned despite the prompt
  EXPECT_EQ(sel[1].original, 6.0);
  EXPECT_EQ(sel[1].line, 10);
  o.explicit_params = {"nonexistent"};
  EXPECT_NE(SelectParams(c.program->params, task, o, &sel).find("no parameter"), std::string::npos);
  // the zero weight by position: a linear range
  o.explicit_params = {"11:17"};
  ASSERT_EQ(SelectParams(c.program->params, task, o, &sel), "");
  ASSERT_EQ(sel.size(), 1u);
  EXPECT_EQ(sel[0].scale, Scale::kLinear);
}

TEST(SelectParams, RewrittenSourceChangesOnlyTheTunedLiterals) {
  const tasks::TaskSpec task = Hovering();
  compiler::Compiled c = compiler::Compile("r.py", kReward, task);
  ASSERT_TRUE(c.program);
  std::vector<TunableParam> sel;
  ASSERT_EQ(SelectParams(c.program->params, task, SelectOptions{}, &sel), "");
  std::vector<runtime::Param> params = c.program->params;
  for (const TunableParam& p : sel)
    params[p.index].value = ToValue(p, p.original == 6.0 ? -0.75 : 0.5);
  const std::string text = compiler::RewriteParams(*c.front_end.source, params);
  // 6.0 -> 6 * 10^-0.75 = 1.067 (4 digits); 5.0 -> 5 * 10^0.5 = 15.81
  std::string expected = kReward;
  expected.replace(expected.find("6.0 *"), 3, "1.067");
  expected.replace(expected.find("5.0 /"), 3, "15.81");
  EXPECT_EQ(text, expected);
  // and it compiles, with the new values as its literals
  compiler::Compiled again = compiler::Compile("tuned.py", text, task);
  ASSERT_TRUE(again.program);
  ASSERT_EQ(again.program->params.size(), c.program->params.size());
  for (size_t i = 0; i < params.size(); ++i)
    EXPECT_EQ(again.program->params[i].original, params[i].value) << i;
}

}  // namespace
}  // namespace rewardc::tuner
