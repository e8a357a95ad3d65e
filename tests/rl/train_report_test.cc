#include "rl/train_report.h"

#include <gtest/gtest.h>

#include <cmath>

namespace rewardc::rl {
namespace {

LearningCurve Curve(const std::vector<double>& rewards) {
  LearningCurve curve;
  curve.component_names = {"a"};
  for (size_t i = 0; i < rewards.size(); ++i) {
    curve.rows.push_back(CurveRow{.step = static_cast<int64_t>(i + 1) * 100,
                                  .episodes = 1,
                                  .episode_reward = rewards[i],
                                  .episode_length = 200,
                                  .components = {0.5}});
  }
  return curve;
}

TEST(TrainReportTest, PlateauConverges) {
  // rises for 40 rows, then flat with small noise for 60 rows
  std::vector<double> r;
  for (int i = 0; i < 40; ++i) r.push_back(-1000.0 + 20.0 * i);
  for (int i = 0; i < 60; ++i) r.push_back(-200.0 + ((i % 2) ? 5.0 : -5.0));
  const Convergence c = DetectConvergence(Curve(r), ConvergenceOptions{});
  EXPECT_TRUE(c.converged);
  // converged somewhere around the end of the rise, not at the very end
  EXPECT_GT(c.step, 3000);
  EXPECT_LT(c.step, 6000);
  EXPECT_NEAR(c.final_value, -200.0, 10.0);
}

TEST(TrainReportTest, StillClimbingDoesNotConverge) {
  std::vector<double> r;
  for (int i = 0; i < 100; ++i) r.push_back(-1000.0 + 10.0 * i);
  EXPECT_FALSE(DetectConvergence(Curve(r), ConvergenceOptions{}).converged);
}

TEST(TrainReportTest, RowsBeforeTheFirstEpisodeAreSkipped) {
  LearningCurve curve = Curve({NAN, NAN, -5, -5, -5, -5});
  const Convergence c = DetectConvergence(curve, ConvergenceOptions{});
  EXPECT_TRUE(c.converged);
  EXPECT_EQ(c.step, 300);
  EXPECT_FALSE(DetectConvergence(LearningCurve{}, ConvergenceOptions{}).converged);
}

TEST(TrainReportTest, CsvHasHeaderAndEmptyCellsForNan) {
  const std::string csv = Curve({NAN, -1.5}).ToCsv();
  EXPECT_EQ(csv,
            "step,episodes,episode_reward,episode_length,a\n"
            "100,1,,200,0.5\n"
            "200,1,-1.5,200,0.5\n");
}

// Component names come from reward text: commas, quotes and letters of any
// script are names too, and a column added by the writer follows them.
TEST(TrainReportTest, CsvQuotesNamesAndAddsColumns) {
  LearningCurve curve = Curve({-1.0, -2.0});
  curve.component_names = {"dist, \"to\" target"};
  const std::string csv = curve.ToCsv({CurveColumn{"success_rate", {NAN, 0.25}}});
  EXPECT_EQ(csv,
            "step,episodes,episode_reward,episode_length,\"dist, \"\"to\"\" target\",success_rate\n"
            "100,1,-1,200,0.5,\n"
            "200,1,-2,200,0.5,0.25\n");
  curve.component_names = {"Höhe über Grund"};
  EXPECT_EQ(curve.ToCsv().substr(0, curve.ToCsv().find('\n')),
            "step,episodes,episode_reward,episode_length,Höhe über Grund");
}

TEST(TrainReportTest, SummaryJsonHasTheReportedFields) {
  TrainSummary s;
  s.converged = true;
  s.converged_step = 1000;
  s.component_names = {"angle", "effort"};
  s.component_means = {-1.0, NAN};
  s.mean_episode_reward = -150.0;
  const nlohmann::json j = s.ToJson();
  EXPECT_EQ(j["converged"], true);
  EXPECT_EQ(j["converged_step"], 1000);
  EXPECT_EQ(j["component_means"]["angle"], -1.0);
  EXPECT_TRUE(j["component_means"]["effort"].is_null());
  EXPECT_EQ(j["mean_episode_reward"], -150.0);
  EXPECT_TRUE(j.contains("timings_seconds"));
  EXPECT_FALSE(s.BriefReport().empty());
}

}  // namespace
}  // namespace rewardc::rl
