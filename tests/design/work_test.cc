// Tests for design/work.h: one reward's assessment, and one tuner
// evaluation, as work items, through their JSON (and CBOR, as dist/ sends
// it) and back.
#include "design/work.h"

#include <gtest/gtest.h>

#include <string>

#include "compiler/compile.h"
#include "design/tune_round.h"
#include "fake_chat.h"
#include "rl/policy_file.h"

namespace rewardc::design {
namespace {

AssessItem Item() {
  AssessItem item;
  item.task = "quadcopter/hovering";
  item.reward_name = "r.py";
  item.reward =
      "import numpy as np\n"
      "def reward_function(copter_pos, target_pos):\n"
      "    d = np.linalg.norm(target_pos - copter_pos)\n"
      "    return 1.0 / (1.0 + d)\n";
  item.options.steps = 4096;
  item.options.eval_trials = 4;
  item.options.threads = 1;
  item.options.train_seed = 7;
  item.options.quick.trials = 2;
  item.options.trace_trials = 1;
  return item;
}

TEST(Work, AnItemSurvivesItsJson) {
  AssessItem item = Item();
  item.options.ppo_set = {"learning_epochs=2"};
  item.evaluate = false;
  const nlohmann::json j = ToJson(item);
  base::Expected<AssessItem> back =
      AssessItemFromJson(nlohmann::json::from_cbor(nlohmann::json::to_cbor(j)));
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(ToJson(*back), j);
  EXPECT_FALSE(AssessItemFromJson({{"kind", "other"}}).ok());
  nlohmann::json broken = j;
  broken.erase("reward");
  base::Expected<AssessItem> missing = AssessItemFromJson(broken);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("malformed work item"), std::string::npos) << missing.error();
}

TEST(Work, TheItemTrainsAsTrainRewardDoesAndItsOutputSurvivesCbor) {
  const AssessItem item = Item();
  base::Expected<nlohmann::json> sent =
      RunWorkItem(ToJson(item), nullptr, testing::Envs());  // loads the task by id
  ASSERT_TRUE(sent.ok()) << sent.error();
  base::Expected<AssessOutput> out =
      AssessOutputFromJson(nlohmann::json::from_cbor(nlohmann::json::to_cbor(*sent)));
  ASSERT_TRUE(out.ok()) << out.error();
  ASSERT_TRUE(out->evaluated);
  EXPECT_EQ(out->eval["trials"], 4);
  EXPECT_FALSE(out->feedback.empty());

  // the same training, called directly: the same policy bytes and curve
  compiler::Compiled compiled =
      compiler::Compile(item.reward_name, item.reward, testing::Hovering());
  ASSERT_NE(compiled.program, nullptr);
  base::Expected<Training> direct =
      TrainReward(testing::Hovering(), *compiled.program, item.options, testing::Envs());
  ASSERT_TRUE(direct.ok()) << direct.error();
  EXPECT_EQ(out->policy, rl::SerializePolicy(direct->policy));
  EXPECT_EQ(out->curve_csv, direct->curve_csv);
  EXPECT_EQ(out->quick_evals.size(), direct->quick_evals.size());
}

TEST(Work, FailuresAreTheItemsErrors) {
  AssessItem bad_settings = Item();
  bad_settings.options.ppo_set = {"learning_epochs=0"};
  base::Expected<AssessOutput> a = RunAssess(bad_settings, &testing::Hovering(), testing::Envs());
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.error().find("learning_epochs"), std::string::npos) << a.error();

  AssessItem no_override = Item();
  no_override.options.ppo_set = {"learning_epochs"};
  EXPECT_FALSE(RunAssess(no_override, &testing::Hovering(), testing::Envs()).ok());

  AssessItem broken = Item();
  broken.reward = "def reward_function(copter_pos):\n    return nope\n";
  base::Expected<AssessOutput> b = RunAssess(broken, &testing::Hovering(), testing::Envs());
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.error().find("does not compile"), std::string::npos) << b.error();

  AssessItem no_task = Item();
  no_task.task = "no/such_task";
  base::Expected<AssessOutput> c = RunAssess(no_task, nullptr, testing::Envs());
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.error().find("no/such_task"), std::string::npos) << c.error();
}

// A tuner evaluation as a work item: through CBOR and back, a worker's run
// (the reward compiled from the item's text) scores what the objective on
// the caller's program scores, and a parameter the reward lacks is the
// item's error.
TEST(Work, ATunerItemScoresWhatTheObjectiveScores) {
  TunePointItem item;
  item.task = "quadcopter/hovering";
  item.reward_name = "w.py";
  item.reward =
      "import numpy as np\n"
      "def reward_function(copter_pos, target_pos):\n"
      "    d = np.linalg.norm(target_pos - copter_pos)\n"
      "    return 2.0 * np.exp(-d) - 0.1 * d\n";
  item.params = {0, 1};
  item.values = {3.5, 0.02};
  item.options = Item().options;
  const nlohmann::json j = ToJson(item);
  base::Expected<TunePointItem> back =
      TunePointItemFromJson(nlohmann::json::from_cbor(nlohmann::json::to_cbor(j)));
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(ToJson(*back), j);

  base::Expected<nlohmann::json> sent = RunWorkItem(j, nullptr, testing::Envs());
  ASSERT_TRUE(sent.ok()) << sent.error();
  base::Expected<tuner::Outcome> worker =
      OutcomeFromJson(nlohmann::json::from_cbor(nlohmann::json::to_cbor(*sent)));
  ASSERT_TRUE(worker.ok()) << worker.error();
  ASSERT_TRUE(worker->ok) << worker->error;
  EXPECT_EQ(worker->steps, 4096);

  compiler::Compiled compiled =
      compiler::Compile(item.reward_name, item.reward, testing::Hovering());
  ASSERT_NE(compiled.program, nullptr);
  const tuner::Outcome here = EvaluateTunePoint(testing::Hovering(), *compiled.program, item.params,
                                                item.values, item.options, testing::Envs());
  EXPECT_EQ(worker->success_rate, here.success_rate);
  EXPECT_EQ(worker->robustness, here.robustness);
  // other values: another score from the same worker's compiled reward
  TunePointItem other = item;
  other.values = {0.05, 5.0};
  base::Expected<nlohmann::json> again = RunWorkItem(ToJson(other), nullptr, testing::Envs());
  ASSERT_TRUE(again.ok()) << again.error();
  EXPECT_NE((*again)["robustness"], (*sent)["robustness"]);

  TunePointItem missing = item;
  missing.params = {0, 9};
  base::Expected<nlohmann::json> bad = RunWorkItem(ToJson(missing), nullptr, testing::Envs());
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("parameter"), std::string::npos) << bad.error();
  nlohmann::json uneven = j;
  uneven["values"] = {1.0};
  EXPECT_FALSE(TunePointItemFromJson(uneven).ok());
}

}  // namespace
}  // namespace rewardc::design
