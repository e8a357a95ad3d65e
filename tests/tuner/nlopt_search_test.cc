#include "tuner/nlopt_search.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace rewardc::tuner {
namespace {

// A smooth bowl with its minimum 0 at (0.3, -0.2), inside [-1, 1]^2.
double Bowl(const std::vector<double>& x) {
  return (x[0] - 0.3) * (x[0] - 0.3) + 2 * (x[1] + 0.2) * (x[1] + 0.2);
}

class EveryAlgorithm : public ::testing::TestWithParam<Algorithm> {};

TEST_P(EveryAlgorithm, ImprovesASmoothObjective) {
  SearchOptions o;
  o.algorithm = GetParam();
  o.max_evaluations = 200;
  o.x_tolerance = 1e-4;
  const std::vector<double> x0 = {-0.8, 0.8};
  const double start = Bowl(x0);
  SearchSummary s = Minimize([](const std::vector<double>& x, bool*) { return Bowl(x); }, x0,
                             {-1, -1}, {1, 1}, o);
  ASSERT_TRUE(s.ok()) << ToString(s.termination) << ": " << s.message;
  EXPECT_LE(s.evaluations, 200);
  EXPECT_LT(s.best_value, start / 10) << ToString(GetParam());
  if (GetParam() != Algorithm::kCrs2 && GetParam() != Algorithm::kEsch) {
    EXPECT_NEAR(s.best_x[0], 0.3, 0.05);
    EXPECT_NEAR(s.best_x[1], -0.2, 0.05);
  }
}

INSTANTIATE_TEST_SUITE_P(Tuner, EveryAlgorithm,
                         ::testing::Values(Algorithm::kBobyqa, Algorithm::kSbplx,
                                           Algorithm::kCobyla, Algorithm::kCrs2, Algorithm::kEsch),
                         [](const auto& info) { return ToString(info.param); });

TEST(Minimize, BudgetCutShort) {
  SearchOptions o;
  o.max_evaluations = 7;
  o.x_tolerance = 0;
  int calls = 0;
  SearchSummary s = Minimize(
      [&](const std::vector<double>& x, bool*) {
        ++calls;
        return Bowl(x);
      },
      {-0.8, 0.8}, {-1, -1}, {1, 1}, o);
  EXPECT_EQ(s.termination, Termination::kMaxEvaluations);
  EXPECT_EQ(calls, 7);
  EXPECT_EQ(s.evaluations, 7);
  EXPECT_TRUE(s.ok());
}

TEST(Minimize, OneVariable) {
  SearchOptions o;
  o.max_evaluations = 60;
  SearchSummary s =
      Minimize([](const std::vector<double>& x, bool*) { return (x[0] - 0.4) * (x[0] - 0.4); },
               {0.0}, {-1}, {1}, o);
  ASSERT_TRUE(s.ok()) << ToString(s.termination) << ": " << s.message;
  EXPECT_NEAR(s.best_x[0], 0.4, 0.05);
}

TEST(Minimize, FailingEvaluationsDoNotStopTheSearch) {
  // most of the box throws or returns NaN; from a valid start the
  // search still finds the bowl's minimum
  for (Algorithm a :
       {Algorithm::kBobyqa, Algorithm::kSbplx, Algorithm::kCobyla, Algorithm::kCrs2}) {
    SearchOptions o;
    o.algorithm = a;
    o.max_evaluations = 80;
    o.failure_value = 100;
    SearchSummary s = Minimize(
        [](const std::vector<double>& x, bool*) -> double {
          if (x[0] < -0.1) throw std::runtime_error("training diverged");
          if (x[1] > 0.1) return std::numeric_limits<double>::quiet_NaN();
          return Bowl(x);
        },
        {0.0, 0.0}, {-1, -1}, {1, 1}, o);
    EXPECT_TRUE(s.ok()) << ToString(a) << ": " << ToString(s.termination) << " " << s.message;
    EXPECT_GE(s.failed_evaluations, 1) << ToString(a);
    EXPECT_LT(s.best_value, 0.05) << ToString(a);
  }
}

TEST(Minimize, EveryEvaluationFailing) {
  SearchOptions o;
  o.max_evaluations = 15;
  SearchSummary s =
      Minimize([](const std::vector<double>&, bool*) -> double { throw std::runtime_error("no"); },
               {0.1, 0.1}, {-1, -1}, {1, 1}, o);
  EXPECT_EQ(s.failed_evaluations, s.evaluations);
  EXPECT_GE(s.evaluations, 1);
  EXPECT_DOUBLE_EQ(s.best_value, o.failure_value);
}

TEST(Minimize, TheFunctionCanStopTheSearch) {
  SearchOptions o;
  o.max_evaluations = 100;
  int calls = 0;
  SearchSummary s = Minimize(
      [&](const std::vector<double>& x, bool* stop) {
        *stop = ++calls == 3;
        return Bowl(x);
      },
      {-0.8, 0.8}, {-1, -1}, {1, 1}, o);
  EXPECT_EQ(s.termination, Termination::kStoppedByCaller);
  EXPECT_EQ(calls, 3);
}

TEST(Minimize, TimeBudget) {
  SearchOptions o;
  o.max_evaluations = 1000;
  o.max_seconds = 0.05;
  o.x_tolerance = 0;
  SearchSummary s = Minimize(
      [](const std::vector<double>& x, bool*) {
        const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(10);
        while (std::chrono::steady_clock::now() < until) {
        }
        return Bowl(x);
      },
      {-0.8, 0.8}, {-1, -1}, {1, 1}, o);
  EXPECT_EQ(s.termination, Termination::kMaxTime);
  EXPECT_LT(s.evaluations, 1000);
}

TEST(Minimize, InvalidProblemsBecomeResults) {
  SearchOptions o;
  auto f = [](const std::vector<double>& x, bool*) { return Bowl(x); };
  EXPECT_EQ(Minimize(f, {0, 0}, {1, -1}, {1, 1}, o).termination,
            Termination::kInvalidArgument);  // empty range
  EXPECT_EQ(Minimize(f, {}, {}, {}, o).termination, Termination::kInvalidArgument);
  o.max_evaluations = 0;
  EXPECT_EQ(Minimize(f, {0, 0}, {-1, -1}, {1, 1}, o).termination, Termination::kInvalidArgument);
}

TEST(Algorithm, Names) {
  Algorithm a;
  for (const char* name : {"bobyqa", "sbplx", "cobyla", "crs2", "esch"}) {
    ASSERT_TRUE(ParseAlgorithm(name, &a));
    EXPECT_EQ(ToString(a), name);
  }
  EXPECT_FALSE(ParseAlgorithm("lbfgs", &a));
}

}  // namespace
}  // namespace rewardc::tuner
