// The paper's 42 reward functions, checked against their tasks, with what a
// careful reviewer expects (shared/corpus/paper/README.md). Skips cleanly when
// the shared folder is absent.
#include <gtest/gtest.h>

#include <map>
#include <set>
#include <string>
#include <vector>

#include "tests/compiler/test_util.h"

namespace rewardc::compiler::corpus_test {
namespace {

using testing::SharedDir;

struct Expectation {
  bool clean;                            // no errors (warnings allowed)
  std::vector<std::string> codes;        // codes that must be reported
  std::vector<std::string> error_names;  // text every one of which some error must mention
  std::vector<std::string> warn_names;   // text some warning must mention
  int line = 0;                          // if set: the first error is on this line
};

const std::map<std::string, Expectation>& Expectations() {
  static const std::map<std::string, Expectation> table = {
      {"manipulator_ball_catching_iter0", {false, {"E0104"}, {"tray_pos", "tray_rot"}, {}}},
      {"manipulator_ball_catching_manual",
       {false,
        {"E0101", "E0103", "E0104", "E0206"},
        {"tool_pos", "ball_linvels", "tool_rot", "self.default_tool_rot", "self.actions",
         "tray_pos", "tray_rot"},
        {"tool_rot_reward"}}},
      {"manipulator_ball_balancing_iter0", {true, {"W0202"}, {}, {"tray_rot"}}},
      {"manipulator_ball_balancing_manual",
       {false,
        {"E0101", "E0103", "E0206"},
        {"tool_pos", "ball_linvels", "tool_rot", "self.default_tool_rot"},
        {}}},
      {"manipulator_ball_pushing_iter0", {true, {"W0103"}, {}, {}}},
      {"manipulator_ball_pushing_manual",
       {false,
        {"E0104", "E0109", "E0103"},
        {"finger_pos", "ball_init_pos", "actions", "self.ball_to_init_dist", "self.actions"},
        {}}},
      {"quadruped_running_iter0", {true, {"W0101"}, {}, {"robot_rot", "actions"}}},
      {"quadruped_running_iter1", {true, {"W0101"}, {}, {"robot_rot"}}},
      {"quadruped_running_iter2", {true, {"W0101"}, {}, {"robot_rot"}}},
      {"quadruped_running_manual", {false, {"E0206"}, {"reward_function"}, {}}},
      {"quadruped_velocity_tracking_iter0", {true, {"W0103", "W0303"}, {}, {"target_vel"}}},
      {"quadruped_velocity_tracking_iter1", {true, {"W0101"}, {}, {"actions"}}},
      {"quadruped_velocity_tracking_iter2", {true, {"W0101"}, {}, {"actions"}}},
      {"quadruped_velocity_tracking_iter3", {false, {"E0005"}, {"("}, {}, 1}},
      {"quadruped_velocity_tracking_manual",
       {false, {"E0101", "E0102"}, {"torch.normtorch.norm", "target_seppd"}, {}}},
      {"quadruped_walking_to_target_manual", {false, {"E0012"}, {"def"}, {}, 1}},
      {"quadcopter_hovering_iter0", {true, {"W0101"}, {}, {"copter_rot"}}},
      {"quadcopter_hovering_iter1", {false, {"E0304", "E0206"}, {"reward_function"}, {}}},
      {"quadcopter_hovering_iter2", {true, {"W0101"}, {}, {"copter_rot"}}},
      {"quadcopter_hovering_manual",
       {false, {"E0012"}, {"root_positions", "self.actions"}, {"target_pos - target_pos"}, 1}},
      {"quadcopter_wind_field_manual",
       {false, {"E0011"}, {"root_positions", "self.actions"}, {"target_pos - target_pos"}, 1}},
      {"quadcopter_velocity_tracking_manual", {false, {"E0011"}, {}, {}, 1}},
  };
  return table;
}

Expectation Lookup(const std::string& stem) {
  auto it = Expectations().find(stem);
  if (it != Expectations().end()) return it->second;
  // the rows the README gives as ranges
  if (stem.rfind("manipulator_ball_pushing_iter", 0) == 0) {
    return {false,
            {"E0101", "W0102", "W0205"},
            {"gripper_ball_distance_penalty"},
            {"gripper_ball_distance_reward"}};
  }
  if (stem.rfind("quadruped_walking_to_target_iter", 0) == 0) return {true, {"W0101"}, {}, {}};
  if (stem.rfind("quadcopter_wind_field_iter", 0) == 0) return {true, {"W0101"}, {}, {}};
  if (stem.rfind("quadcopter_velocity_tracking_iter", 0) == 0) return {true, {"W0101"}, {}, {}};
  ADD_FAILURE() << "no expectation for " << stem;
  return {true, {}, {}, {}};
}

using Row = testing::CorpusRow;
std::vector<Row> Index() { return testing::CorpusIndex(); }

TEST(Corpus, EveryFileMeetsTheReviewersExpectations) {
  if (SharedDir().empty()) GTEST_SKIP() << "../shared/corpus is not present";
  const std::vector<Row> rows = Index();
  ASSERT_EQ(rows.size(), 42u);
  for (const Row& row : rows) {
    SCOPED_TRACE(row.file);
    const std::string text = testing::ReadFile(SharedDir() / "corpus/paper" / row.file);
    FrontEnd fe = RunFrontEnd(row.file, text, testing::Task(row.task));
    const std::string stem = row.file.substr(0, row.file.size() - 3);
    const Expectation want = Lookup(stem);
    const std::string shown = testing::Rendered(fe);
    EXPECT_EQ(fe.ok(), want.clean) << shown;
    for (const std::string& code : want.codes)
      EXPECT_TRUE(testing::HasCode(fe, code.c_str())) << code << "\n" << shown;
    auto mentioned = [&](const std::string& name, Severity sev) {
      for (const Diagnostic& d : fe.sink.diagnostics()) {
        if (d.severity != sev) continue;
        std::string all = d.message;
        for (const std::string& h : d.helps) all += " " + h;
        if (all.find(name) != std::string::npos) return true;
      }
      return false;
    };
    for (const std::string& n : want.error_names)
      EXPECT_TRUE(mentioned(n, Severity::kError)) << n << "\n" << shown;
    for (const std::string& n : want.warn_names)
      EXPECT_TRUE(mentioned(n, Severity::kWarning)) << n << "\n" << shown;
    if (want.line != 0) {
      const Diagnostic* first = nullptr;
      for (const Diagnostic& d : fe.sink.diagnostics()) {
        if (d.severity == Severity::kError) {
          first = &d;
          break;
        }
      }
      ASSERT_NE(first, nullptr);
      EXPECT_EQ(fe.source->Position(first->span.begin).line, want.line) << shown;
    }
  }
}

// One mistake, one message: no error is reported twice at the same place, and
// files with a single slip get few errors.
TEST(Corpus, NoCascades) {
  if (SharedDir().empty()) GTEST_SKIP() << "../shared/corpus is not present";
  for (const Row& row : Index()) {
    SCOPED_TRACE(row.file);
    FrontEnd fe = RunFrontEnd(row.file, testing::ReadFile(SharedDir() / "corpus/paper" / row.file),
                              testing::Task(row.task));
    std::set<std::pair<uint32_t, int>> seen;
    for (const Diagnostic& d : fe.sink.diagnostics()) {
      EXPECT_TRUE(seen.insert({d.span.begin, static_cast<int>(d.code)}).second)
          << testing::Rendered(fe);
    }
    EXPECT_LE(fe.sink.error_count(), 10) << testing::Rendered(fe);
  }
}

}  // namespace
}  // namespace rewardc::compiler::corpus_test
