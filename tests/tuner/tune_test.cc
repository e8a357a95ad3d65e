#include "tuner/tune.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace rewardc::tuner {
namespace {

std::vector<TunableParam> TwoWeights() {
  SelectOptions o;
  TunableParam a = MakeBounds(5.0, o);
  a.index = 0;
  a.name = "distance";
  TunableParam b = MakeBounds(6.0, o);
  b.index = 1;
  b.name = "spin";
  return {a, b};
}

// A fake "training": success rises smoothly as the spin weight falls and the
// distance weight rises (best at distance 20, spin 0.8); the held-out seeds
// shift it a little. It records the seeds it was called with.
struct FakeObjective {
  std::vector<Seeds> calls;
  Outcome operator()(const std::vector<double>& v, const Seeds& s) {
    calls.push_back(s);
    const double d = std::log10(v[0] / 20.0), w = std::log10(v[1] / 0.8);
    const double score = std::exp(-(d * d + w * w) * 2.0) - (s.train_seed == 7 ? 0.02 : 0.0);
    Outcome o;
    o.ok = true;
    o.success_rate = std::floor(score * 100) / 100;  // steps of 1 %, as 100 trials give
    o.robustness = score - 0.5;
    return o;
  }
};

TEST(ObjectiveValue, SuccessThenRobustness) {
  Outcome a{true, "", 0.5, 0.0};
  Outcome b{true, "", 0.5, 2.0};
  Outcome c{true, "", 0.51, -100.0};
  const double w = TuneOptions{}.robustness_weight;
  EXPECT_LT(ObjectiveValue(a, w), ObjectiveValue(b, w));
  EXPECT_LT(ObjectiveValue(b, w), ObjectiveValue(c, w));  // one trial in 100 beats any robustness
  EXPECT_EQ(ObjectiveValue(Outcome{}, w), kFailedObjective);
  EXPECT_LT(kFailedObjective, ObjectiveValue(Outcome{true, "", 0.0, -1e9}, w));
  EXPECT_EQ(ObjectiveValue(Outcome{true, "", 0.5, std::nan("")}, w), kFailedObjective);
}

TEST(Tune, ImprovesAFakeObjectiveWithCommonSeeds) {
  FakeObjective fake;
  TuneOptions o;
  o.search.max_evaluations = 40;
  TuneSummary s = Tune(TwoWeights(), std::ref(fake), o);
  ASSERT_TRUE(s.ok()) << s.termination << ": " << s.message;
  EXPECT_LE(s.evaluations(), 40);
  // the first evaluation is the untuned reward
  EXPECT_EQ(s.history.front().values, (std::vector<double>{5.0, 6.0}));
  ASSERT_GE(s.incumbent, 1);
  EXPECT_GT(s.history[s.incumbent].objective, s.history.front().objective + 0.3);
  // the search used one pair of seeds; the last two calls were the held-out ones
  ASSERT_EQ(fake.calls.size(), s.history.size() + 2);
  for (size_t i = 0; i < s.history.size(); ++i)
    EXPECT_EQ(fake.calls[i].train_seed, o.search_seeds.train_seed);
  EXPECT_EQ(fake.calls.back().train_seed, o.heldout_seeds.train_seed);
  EXPECT_EQ(fake.calls.back().eval_seed, o.heldout_seeds.eval_seed);
  EXPECT_TRUE(s.tuned_heldout.ok);
  EXPECT_GT(s.tuned_heldout.success_rate, s.untuned_heldout.success_rate);
  // values stay in their boxes and keep their sign
  for (const Evaluation& e : s.history) {
    EXPECT_GE(e.values[0], 0.5);
    EXPECT_LE(e.values[0], 50.0);
    EXPECT_GE(e.values[1], 0.6);
    EXPECT_LE(e.values[1], 60.0);
  }
  // the reports
  const nlohmann::json j = s.ToJson();
  EXPECT_EQ(j["evaluations"], s.evaluations());
  EXPECT_EQ(j["parameters"].size(), 2u);
  EXPECT_EQ(j["parameters"][1]["old"], 6.0);
  EXPECT_TRUE(j.contains("untuned_heldout_success_rate"));
  EXPECT_TRUE(j.contains("tuned_heldout_success_rate"));
  EXPECT_TRUE(j.contains("wall_seconds"));
  const std::string csv = s.HistoryCsv();
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "evaluation,distance,spin,objective,success_rate,robustness,ok,seconds");
  EXPECT_EQ(static_cast<int>(std::count(csv.begin(), csv.end(), '\n')), s.evaluations() + 1);
  EXPECT_NE(s.BriefReport().find("held-out"), std::string::npos);
}

TEST(Tune, EveryAlgorithmImprovesTheFakeObjective) {
  for (Algorithm a : {Algorithm::kBobyqa, Algorithm::kSbplx, Algorithm::kCobyla, Algorithm::kCrs2,
                      Algorithm::kEsch}) {
    FakeObjective fake;
    TuneOptions o;
    o.search.algorithm = a;
    o.search.max_evaluations = 40;
    o.heldout = false;
    TuneSummary s = Tune(TwoWeights(), std::ref(fake), o);
    ASSERT_TRUE(s.ok()) << ToString(a) << ": " << s.termination << " " << s.message;
    EXPECT_GT(s.history[s.incumbent].objective, s.history.front().objective + 0.2) << ToString(a);
  }
}

TEST(Tune, BudgetCutShort) {
  FakeObjective fake;
  TuneOptions o;
  o.search.max_evaluations = 5;
  o.search.x_tolerance = 0;
  TuneSummary s = Tune(TwoWeights(), std::ref(fake), o);
  EXPECT_EQ(s.termination, "max_evaluations");
  EXPECT_LE(s.evaluations(), 5);
  EXPECT_TRUE(s.ok());
  o.search.max_evaluations = 1;  // only the untuned reward
  s = Tune(TwoWeights(), std::ref(fake), o);
  EXPECT_EQ(s.evaluations(), 1);
  EXPECT_EQ(s.tuned_values, (std::vector<double>{5.0, 6.0}));
}

TEST(Tune, StopsAtTheTargetSuccessRate) {
  TuneOptions o;
  o.stop_success_rate = 0.3;
  o.heldout = false;
  FakeObjective fake;
  TuneSummary s = Tune(TwoWeights(), std::ref(fake), o);
  EXPECT_EQ(s.termination, "target_reached");
  EXPECT_GE(s.history.back().outcome.success_rate, 0.3);
}

TEST(Tune, FailingObjectiveDoesNotCrash) {
  // throws on one side, NaN on another, a failed outcome elsewhere, works near the optimum
  int calls = 0;
  auto objective = [&](const std::vector<double>& v, const Seeds& s) -> Outcome {
    ++calls;
    if (v[1] > 10) throw std::runtime_error("training diverged");
    if (v[0] < 2) return Outcome{true, "", std::numeric_limits<double>::quiet_NaN(), 0};
    if (calls % 3 == 0) return Outcome{false, "non-finite rewards: 12", 0, 0};
    FakeObjective f;
    return f(v, s);
  };
  TuneOptions o;
  o.search.max_evaluations = 30;
  TuneSummary s = Tune(TwoWeights(), objective, o);
  ASSERT_TRUE(s.ok()) << s.termination << ": " << s.message;
  int failed = 0;
  for (const Evaluation& e : s.history) {
    if (!e.outcome.ok) {
      ++failed;
      EXPECT_EQ(e.objective, kFailedObjective);
      EXPECT_FALSE(e.outcome.error.empty());
    }
  }
  EXPECT_GE(failed, 1);
  EXPECT_TRUE(s.history[s.incumbent].outcome.ok);

  // every evaluation failing: the untuned values come back, with the reason
  auto broken = [](const std::vector<double>&, const Seeds&) -> Outcome {
    throw std::runtime_error("boom");
  };
  o.search.max_evaluations = 6;
  s = Tune(TwoWeights(), broken, o);
  EXPECT_EQ(s.tuned_values, (std::vector<double>{5.0, 6.0}));
  EXPECT_FALSE(s.tuned_heldout.ok);
  EXPECT_NE(s.tuned_heldout.error.find("boom"), std::string::npos);
}

TEST(Tune, InvalidOptions) {
  FakeObjective fake;
  TuneOptions o;
  o.robustness_weight = 0.7;
  TuneSummary s = Tune(TwoWeights(), std::ref(fake), o);
  EXPECT_EQ(s.termination, "invalid_options");
  EXPECT_FALSE(s.ok());
  EXPECT_TRUE(fake.calls.empty());
  EXPECT_EQ(Tune({}, std::ref(fake), TuneOptions{}).termination, "invalid_options");
}

}  // namespace
}  // namespace rewardc::tuner
