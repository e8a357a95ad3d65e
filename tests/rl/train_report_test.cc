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

TEST(TrainReportTest, CsvHasPerEpisodeColumnsAndTheLatestQuickEvaluation) {
  LearningCurve curve = Curve({NAN, -1.5, -1.0});
  for (CurveRow& row : curve.rows) row.episode_components = {row.episode_reward};
  curve.quick_evals = {{.step = 200, .trials = 5, .success_rate = 0.4, .mean_episode_steps = 9}};
  EXPECT_EQ(curve.ToCsv(),
            "step,episodes,episode_reward,episode_length,a,per_episode:a,success_rate\n"
            "100,1,,200,0.5,,\n"
            "200,1,-1.5,200,0.5,-1.5,0.4\n"
            "300,1,-1,200,0.5,-1,0.4\n");
}

// A curve of 20 rows, one episode ending in every other row.
LearningCurve SparseCurve() {
  LearningCurve curve;
  curve.component_names = {"a", "b"};
  double carried = NAN;
  for (int i = 0; i < 20; ++i) {
    CurveRow row{.step = (i + 1) * 100, .episodes = i % 2, .components = {0.0, 0.0}};
    if (row.episodes > 0) carried = i;
    row.episode_reward = carried;
    row.episode_length = carried;
    row.episode_components = {carried, 2.0};
    curve.rows.push_back(row);
  }
  return curve;
}

TEST(TrainReportTest, CheckpointsAverageTheEpisodesSinceTheLastOne) {
  const LearningCurve curve = SparseCurve();
  const std::vector<Checkpoint> points = SelectCheckpoints(curve, 10);
  ASSERT_EQ(points.size(), 10u);
  // rows 2k and 2k + 1: only row 2k + 1 ended an episode, with value 2k + 1
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(points[k].step, (2 * k + 2) * 100);
    EXPECT_DOUBLE_EQ(points[k].episode_reward, 2 * k + 1);
    ASSERT_EQ(points[k].components.size(), 2u);
    EXPECT_DOUBLE_EQ(points[k].components[0], 2 * k + 1);
    EXPECT_DOUBLE_EQ(points[k].components[1], 2.0);
    EXPECT_TRUE(std::isnan(points[k].success_rate));
  }
  // fewer rows than checkpoints: one per row
  EXPECT_EQ(SelectCheckpoints(Curve({1, 2, 3}), 10).size(), 3u);
  EXPECT_TRUE(SelectCheckpoints(LearningCurve{}, 10).empty());
}

TEST(TrainReportTest, CheckpointsFollowTheQuickEvaluations) {
  LearningCurve curve = SparseCurve();
  curve.quick_evals = {{.step = 450, .trials = 20, .success_rate = 0.1, .mean_episode_steps = 50},
                       {.step = 2000, .trials = 20, .success_rate = 0.9, .mean_episode_steps = 70}};
  const std::vector<Checkpoint> points = SelectCheckpoints(curve, 10);
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[0].step, 400);                   // the last row at or before step 450
  EXPECT_DOUBLE_EQ(points[0].episode_reward, 2.0);  // rows 1 and 3 ended episodes 1 and 3
  EXPECT_DOUBLE_EQ(points[0].success_rate, 0.1);
  EXPECT_DOUBLE_EQ(points[0].eval_episode_steps, 50);
  EXPECT_EQ(points[0].eval_trials, 20);
  EXPECT_EQ(points[1].step, 2000);
  EXPECT_DOUBLE_EQ(points[1].episode_reward, 12.0);  // rows 5, 7, ..., 19
  EXPECT_DOUBLE_EQ(points[1].success_rate, 0.9);
}

TEST(TrainReportTest, SummaryJsonRoundTripKeepsCheckpointsAndComponentOrder) {
  TrainSummary s;
  s.total_steps = 2000;
  s.component_names = {"zeta", "alpha"};  // not alphabetical
  s.component_means = {1.0, 2.0};
  s.component_episode_means = {10.0, NAN};
  LearningCurve curve = SparseCurve();
  curve.quick_evals = {{.step = 2000, .trials = 20, .success_rate = 0.5, .mean_episode_steps = 60}};
  s.checkpoints = SelectCheckpoints(curve);
  const base::Expected<TrainSummary> read =
      TrainSummary::FromJson(nlohmann::json::parse(s.ToJson().dump()));
  ASSERT_TRUE(read) << read.error();
  const TrainSummary& back = *read;
  EXPECT_EQ(back.component_names, s.component_names);
  EXPECT_EQ(back.component_means, s.component_means);
  ASSERT_EQ(back.component_episode_means.size(), 2u);
  EXPECT_EQ(back.component_episode_means[0], 10.0);
  EXPECT_TRUE(std::isnan(back.component_episode_means[1]));
  ASSERT_EQ(back.checkpoints.size(), 1u);
  EXPECT_EQ(back.checkpoints[0].step, 2000);
  EXPECT_EQ(back.checkpoints[0].components, s.checkpoints[0].components);
  EXPECT_EQ(back.checkpoints[0].success_rate, 0.5);
  EXPECT_EQ(back.checkpoints[0].eval_trials, 20);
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
