// A per-env scalar against a per-env vector in torch code: `s * v` is read per
// environment with a warning (W0207, torch would not broadcast it), and the
// torch forms `s.unsqueeze(-1) * v`, `s[:, None] * v` and, against a matrix,
// `s.unsqueeze(-1).unsqueeze(-1) * m` compile to the same program.
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "compiler/compile.h"
#include "runtime/obs_layout.h"
#include "tests/compiler/test_util.h"

namespace rewardc::compiler::torch_broadcast_test {
namespace {

// The totals of a compiled reward on `n` seeded random envs.
std::vector<double> Totals(Compiled& c, int n) {
  runtime::ObsBatch batch(&c.layout, n);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (size_t f = 0; f < c.layout.fields().size(); ++f) {
    for (int e = 0; e < n; ++e) {
      std::vector<double> v(static_cast<size_t>(c.layout.fields()[f].dim));
      for (double& x : v) x = u(rng);
      batch.SetEnv(static_cast<int>(f), e, v);
    }
  }
  std::vector<double> totals(static_cast<size_t>(n));
  std::vector<double> comps(c.program->components.size() * static_cast<size_t>(n));
  c.program->Evaluate(batch, totals, comps);
  return totals;
}

std::string Reward(const std::string& product) {
  return "import torch\n\n"
         "def compute_reward(copter_pos, target_pos, copter_linvels):\n"
         "    d = torch.norm(copter_pos - target_pos, dim=-1)\n"
         "    v = " +
         product +
         "\n"
         "    return -torch.sum(v * copter_linvels, dim=-1)\n";
}

TEST(TorchBroadcast, ScalarTimesVectorWarnsAndTheTorchFormsAreTheSame) {
  const tasks::TaskSpec& task = testing::Task("quadcopter/hovering");
  Compiled plain = Compile("r.py", Reward("d * (target_pos - copter_pos)"), task);
  ASSERT_TRUE(plain.program) << testing::Rendered(plain.front_end);
  ASSERT_TRUE(testing::HasCode(plain.front_end, "W0207")) << testing::Rendered(plain.front_end);
  const std::string text = testing::Rendered(plain.front_end);
  for (const char* want : {"`d` is a (num_envs,) tensor in torch code and `target_pos - "
                           "copter_pos` a (num_envs, 3)",
                           "write `d.unsqueeze(-1) * (target_pos - copter_pos)` or `d[:, None] "
                           "* (target_pos - copter_pos)`"})
    EXPECT_NE(text.find(want), std::string::npos) << want << "\n" << text;
  const std::vector<double> want = Totals(plain, 16);
  for (const char* form :
       {"d.unsqueeze(-1) * (target_pos - copter_pos)", "d[:, None] * (target_pos - copter_pos)",
        "d[..., None] * (target_pos - copter_pos)",
        "torch.unsqueeze(d, -1) * (target_pos - copter_pos)"}) {
    Compiled c = Compile("r.py", Reward(form), task);
    ASSERT_TRUE(c.program) << form << "\n" << testing::Rendered(c.front_end);
    EXPECT_FALSE(testing::HasCode(c.front_end, "W0207")) << form;
    EXPECT_EQ(c.program->varying_code.size(), plain.program->varying_code.size()) << form;
    EXPECT_EQ(Totals(c, 16), want) << form;
  }
}

TEST(TorchBroadcast, NumpyCodeAndUnbatchedScalarsGetNoWarning) {
  const tasks::TaskSpec& task = testing::Task("quadcopter/hovering");
  // numpy code holds one environment: a scalar times a vector is per env
  Compiled numpy = Compile("r.py",
                           "import numpy as np\n\n"
                           "def reward_function(copter_pos, target_pos):\n"
                           "    d = np.linalg.norm(copter_pos - target_pos)\n"
                           "    return -np.sum(d * (target_pos - copter_pos))\n",
                           task);
  ASSERT_TRUE(numpy.program) << testing::Rendered(numpy.front_end);
  EXPECT_FALSE(testing::HasCode(numpy.front_end, "W0207"));
  // a Python float has no batch axis
  Compiled scaled = Compile("r.py", Reward("2.0 * (target_pos - copter_pos)"), task);
  ASSERT_TRUE(scaled.program) << testing::Rendered(scaled.front_end);
  EXPECT_FALSE(testing::HasCode(scaled.front_end, "W0207"));
}

TEST(TorchBroadcast, ChainedUnsqueezeScalesAMatrix) {
  const tasks::TaskSpec& task = testing::Task("tests/wild/tasks/isaacgym/anymal.toml");
  auto reward = [](const std::string& scale) {
    return "import torch\n\n"
           "def compute_reward(root_states, contact_forces):\n"
           "    s = torch.norm(root_states[:, 7:10], dim=-1)\n"
           "    m = " +
           scale +
           "\n"
           "    return torch.sum(torch.norm(m, dim=-1), dim=-1)\n";
  };
  Compiled chained =
      Compile("r.py", reward("s.unsqueeze(-1).unsqueeze(-1) * contact_forces"), task);
  ASSERT_TRUE(chained.program) << testing::Rendered(chained.front_end);
  EXPECT_FALSE(testing::HasCode(chained.front_end, "W0207"));
  // per environment the same as the scalar times the matrix (W0207 in torch)
  Compiled plain = Compile("r.py", reward("s * contact_forces"), task);
  ASSERT_TRUE(plain.program) << testing::Rendered(plain.front_end);
  EXPECT_TRUE(testing::HasCode(plain.front_end, "W0207"));
  EXPECT_EQ(Totals(chained, 8), Totals(plain, 8));
  // a vector's extra axis stays an error: a (k, 1) matrix combines with nothing
  Compiled column =
      Compile("r.py", reward("root_states[:, 0:3].unsqueeze(-1) * contact_forces"), task);
  EXPECT_EQ(column.program, nullptr);
  EXPECT_TRUE(testing::HasCode(column.front_end, "E0201")) << testing::Rendered(column.front_end);
}

}  // namespace
}  // namespace rewardc::compiler::torch_broadcast_test
