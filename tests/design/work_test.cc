// Tests for design/work.h: one reward's assessment, and one tuner
// evaluation, as work items, through their JSON (and CBOR, as dist/ sends
// it) and back.
#include "design/work.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <regex>
#include <string>

#include "base/files.h"
#include "compiler/compile.h"
#include "design/tune_round.h"
#include "fake_chat.h"
#include "rl/policy_file.h"

namespace rewardc::design {
namespace {

namespace fs = std::filesystem;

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

// A task constant set by a constants overlay: the tuner's work items carry
// the overlay, so a worker that loads the task file itself scores what the
// caller, whose task has the overlay applied, scores; without the overlay it
// would start from the task file's value.
TEST(Work, ATunerItemCarriesTheConstantsOverlay) {
  const fs::path dir =
      fs::path(::testing::TempDir()) / "design_tests" / ("constants-" + std::to_string(::getpid()));
  fs::create_directories(dir / "quadcopter");  // the id follows the file's place
  std::string text = *base::ReadFile((tasks::TasksDir() / "quadcopter/hovering.toml").string());
  text = std::regex_replace(text, std::regex("\nmanual_reward = [^\n]*"), "");
  text += "\n[constants]\nreach = 0.5\n";
  const fs::path task_file = dir / "quadcopter" / "hovering.toml";
  ASSERT_TRUE(base::WriteFileAtomic(task_file.string(), text).ok());
  tasks::LoadResult loaded = tasks::LoadTask(task_file.string());
  ASSERT_TRUE(loaded.spec.has_value()) << tasks::ToString(loaded.errors.at(0));
  const std::string overlay = "[constants]\nreach = 8.0\n";
  tasks::TaskSpec tuned_task = *loaded.spec;
  ASSERT_TRUE(tasks::ApplyConstantOverlay(overlay, "o.toml", &tuned_task).empty());

  TunePointItem item;
  item.task = task_file.string();
  item.constants = overlay;
  item.reward_name = "c.py";
  item.reward =
      "import numpy as np\n"
      "def reward_function(copter_pos, target_pos, reach):\n"
      "    d = np.linalg.norm(target_pos - copter_pos)\n"
      "    return np.exp(-d / reach) + 0.5\n";
  compiler::Compiled here = compiler::Compile(item.reward_name, item.reward, tuned_task);
  ASSERT_NE(here.program, nullptr);
  for (size_t i = 0; i < here.program->params.size(); ++i) {
    // the literal 0.5 is tuned; reach keeps the overlay's value
    if (!here.program->params[i].task_constant) item.params = {static_cast<int>(i)};
  }
  ASSERT_EQ(item.params.size(), 1u);
  item.values = {0.25};
  item.options = Item().options;
  const nlohmann::json j = ToJson(item);
  base::Expected<TunePointItem> back = TunePointItemFromJson(j);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back->constants, overlay);

  const tuner::Outcome expected = EvaluateTunePoint(tuned_task, *here.program, item.params,
                                                    item.values, item.options, testing::Envs());
  base::Expected<nlohmann::json> sent = RunWorkItem(j, nullptr, testing::Envs());
  ASSERT_TRUE(sent.ok()) << sent.error();
  base::Expected<tuner::Outcome> worker = OutcomeFromJson(*sent);
  ASSERT_TRUE(worker.ok()) << worker.error();
  EXPECT_EQ(worker->robustness, expected.robustness);

  TunePointItem plain = item;
  plain.constants.clear();
  base::Expected<nlohmann::json> without = RunWorkItem(ToJson(plain), nullptr, testing::Envs());
  ASSERT_TRUE(without.ok()) << without.error();
  EXPECT_NE((*without)["robustness"], (*sent)["robustness"]);

  TunePointItem bad = item;
  bad.constants = "[constants]\nspeed = 1.0\n";
  base::Expected<nlohmann::json> refused = RunWorkItem(ToJson(bad), nullptr, testing::Envs());
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().find("overlay"), std::string::npos) << refused.error();
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rewardc::design
