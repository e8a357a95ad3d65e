#include "tuner/tune.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "base/files.h"

namespace rewardc::tuner {
namespace {

std::vector<TunableParam> TwoWeights() {
  SelectOptions o;
  o.factor = 10;
  TunableParam a = MakeBounds(5.0, o);
  a.index = 0;
  a.name = "distance";
  TunableParam b = MakeBounds(6.0, o);
  b.index = 1;
  b.name = "spin";
  return {a, b};
}

constexpr int64_t kFull = 900;  // env steps of a full fake training

// A fake "training": success rises smoothly as the spin weight falls and the
// distance weight rises (best at distance 20, spin 0.8); a training of a
// fraction of the full length gets that fraction of the score, and the
// held-out seeds shift it a little. It records the seeds and lengths it was
// called with.
struct FakeObjective {
  std::vector<Seeds> calls;
  std::vector<int64_t> lengths;
  Outcome operator()(const std::vector<double>& v, const Seeds& s, int64_t steps) {
    calls.push_back(s);
    lengths.push_back(steps);
    const double d = std::log10(v[0] / 20.0), w = std::log10(v[1] / 0.8);
    const double score =
        (std::exp(-(d * d + w * w) * 2.0) - (s.train_seed == 7 ? 0.02 : 0.0)) * steps / kFull;
    Outcome o;
    o.ok = true;
    o.success_rate = std::floor(score * 100) / 100;  // steps of 1 %, as 100 trials give
    o.robustness = score - 0.5;
    o.steps = steps;
    return o;
  }
};

TuneOptions Options(Schedule schedule, double budget) {
  TuneOptions o;
  o.schedule = schedule;
  o.budget = budget;
  o.full_steps = kFull;
  return o;
}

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

TEST(Tune, FullScheduleImprovesAFakeObjectiveWithCommonSeeds) {
  FakeObjective fake;
  TuneOptions o = Options(Schedule::kFull, 40);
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
            "evaluation,distance,spin,objective,success_rate,robustness,ok,seconds,steps,bracket,"
            "rung");
  // every evaluation a full training, the held-out ones too
  for (int64_t n : fake.lengths) EXPECT_EQ(n, kFull);
  EXPECT_EQ(s.search_steps(), kFull * s.evaluations());
  EXPECT_EQ(j["total_training_steps"], kFull * (s.evaluations() + 2));
  EXPECT_EQ(j["schedule"], "full");
  EXPECT_EQ(static_cast<int>(std::count(csv.begin(), csv.end(), '\n')), s.evaluations() + 1);
  EXPECT_NE(s.BriefReport().find("held-out"), std::string::npos);
}

TEST(Tune, EveryAlgorithmImprovesTheFakeObjective) {
  for (Algorithm a : {Algorithm::kBobyqa, Algorithm::kSbplx, Algorithm::kCobyla, Algorithm::kCrs2,
                      Algorithm::kEsch}) {
    FakeObjective fake;
    TuneOptions o = Options(Schedule::kFull, 40);
    o.search.algorithm = a;
    o.heldout = false;
    TuneSummary s = Tune(TwoWeights(), std::ref(fake), o);
    ASSERT_TRUE(s.ok()) << ToString(a) << ": " << s.termination << " " << s.message;
    EXPECT_GT(s.history[s.incumbent].objective, s.history.front().objective + 0.2) << ToString(a);
  }
}

TEST(Tune, BudgetCutShort) {
  FakeObjective fake;
  TuneOptions o = Options(Schedule::kFull, 5);
  o.search.x_tolerance = 0;
  TuneSummary s = Tune(TwoWeights(), std::ref(fake), o);
  EXPECT_EQ(s.termination, "max_evaluations");
  EXPECT_LE(s.evaluations(), 5);
  EXPECT_TRUE(s.ok());
  o.budget = 1;  // only the untuned reward
  s = Tune(TwoWeights(), std::ref(fake), o);
  EXPECT_EQ(s.evaluations(), 1);
  EXPECT_EQ(s.tuned_values, (std::vector<double>{5.0, 6.0}));
  o.schedule = Schedule::kHalving;  // too little for a bracket: the untuned reward at full length
  s = Tune(TwoWeights(), std::ref(fake), o);
  ASSERT_EQ(s.evaluations(), 1);
  EXPECT_TRUE(s.history[0].full);
  EXPECT_EQ(s.tuned_values, (std::vector<double>{5.0, 6.0}));
}

TEST(Tune, StopsAtTheTargetSuccessRate) {
  TuneOptions o = Options(Schedule::kFull, 40);
  o.stop_success_rate = 0.3;
  o.heldout = false;
  FakeObjective fake;
  TuneSummary s = Tune(TwoWeights(), std::ref(fake), o);
  EXPECT_EQ(s.termination, "target_reached");
  EXPECT_GE(s.history.back().outcome.success_rate, 0.3);
  // halving: only a full-length evaluation counts
  o.schedule = Schedule::kHalving;
  s = Tune(TwoWeights(), std::ref(fake), o);
  EXPECT_EQ(s.termination, "target_reached");
  EXPECT_TRUE(s.history.back().full);
  EXPECT_GE(s.history.back().outcome.success_rate, 0.3);
  for (const Evaluation& e : s.history) {
    if (!e.full) continue;
    if (e.number != s.history.back().number) {
      EXPECT_LT(e.outcome.success_rate, 0.3);
    }
  }
}

TEST(Tune, FailingObjectiveDoesNotCrash) {
  // throws on one side, NaN on another, a failed outcome elsewhere, works near the optimum
  int calls = 0;
  auto objective = [&](const std::vector<double>& v, const Seeds& s, int64_t steps) -> Outcome {
    ++calls;
    if (v[1] > 10) throw std::runtime_error("training diverged");
    if (v[0] < 2) return Outcome{true, "", std::numeric_limits<double>::quiet_NaN(), 0, steps};
    if (calls % 3 == 0) return Outcome{false, "non-finite rewards: 12", 0, 0, steps};
    FakeObjective f;
    return f(v, s, steps);
  };
  TuneOptions o = Options(Schedule::kFull, 30);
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
  auto broken = [](const std::vector<double>&, const Seeds&, int64_t) -> Outcome {
    throw std::runtime_error("boom");
  };
  o.budget = 6;
  s = Tune(TwoWeights(), broken, o);
  EXPECT_EQ(s.tuned_values, (std::vector<double>{5.0, 6.0}));
  EXPECT_FALSE(s.tuned_heldout.ok);
  EXPECT_NE(s.tuned_heldout.error.find("boom"), std::string::npos);
}

TEST(Tune, InvalidOptions) {
  FakeObjective fake;
  TuneOptions o = Options(Schedule::kHalving, 15);
  o.robustness_weight = 0.7;
  TuneSummary s = Tune(TwoWeights(), std::ref(fake), o);
  EXPECT_EQ(s.termination, "invalid_options");
  EXPECT_FALSE(s.ok());
  EXPECT_TRUE(fake.calls.empty());
  EXPECT_EQ(Tune({}, std::ref(fake), Options(Schedule::kHalving, 15)).termination,
            "invalid_options");
  EXPECT_EQ(Tune(TwoWeights(), std::ref(fake), TuneOptions{}).termination,
            "invalid_options");  // no full_steps
  o = Options(Schedule::kHalving, 0.5);
  EXPECT_EQ(Tune(TwoWeights(), std::ref(fake), o).termination, "invalid_options");
  o = Options(Schedule::kHalving, 15);
  o.halving.eta = 1;
  EXPECT_EQ(Tune(TwoWeights(), std::ref(fake), o).termination, "invalid_options");
  EXPECT_TRUE(fake.calls.empty());
}

TEST(Halving, RungLengthsAreWholeIterations) {
  TuneOptions o = Options(Schedule::kHalving, 15);
  o.full_steps = 2'000'000;
  o.step_multiple = 4096;
  EXPECT_EQ(RungSteps(o), (std::vector<int64_t>{221'184, 667'648, 2'000'000}));
  o.full_steps = 4096;  // shorter than one iteration: one rung, at full length
  EXPECT_EQ(RungSteps(o), (std::vector<int64_t>{4096}));
  o.full_steps = 3 * 4096;  // a ninth rounds to a third
  EXPECT_EQ(RungSteps(o), (std::vector<int64_t>{4096, 3 * 4096}));
  o.full_steps = 900;
  o.step_multiple = 1;
  EXPECT_EQ(RungSteps(o), (std::vector<int64_t>{100, 300, 900}));
  EXPECT_DOUBLE_EQ(BracketCost(27, 3, RungSteps(o), 900), 27 / 9.0 + 9 / 3.0 + 3);
  EXPECT_DOUBLE_EQ(BracketCost(10, 3, RungSteps(o), 900), 10 / 9.0 + 4 / 3.0 + 2);
}

TEST(Halving, PointsFillTheBoxAndRepeat) {
  const std::vector<double> lo = {-2, 0}, hi = {2, 1};
  const auto a = HaltonPoints(lo, hi, 50, 1, 0);
  ASSERT_EQ(a.size(), 50u);
  int quadrant[4] = {0, 0, 0, 0};
  for (const std::vector<double>& x : a) {
    ASSERT_EQ(x.size(), 2u);
    EXPECT_GE(x[0], -2);
    EXPECT_LT(x[0], 2);
    EXPECT_GE(x[1], 0);
    EXPECT_LT(x[1], 1);
    ++quadrant[(x[0] > 0 ? 1 : 0) + (x[1] > 0.5 ? 2 : 0)];
  }
  for (int q : quadrant) EXPECT_GE(q, 9);  // low discrepancy: about 12 each
  EXPECT_EQ(HaltonPoints(lo, hi, 50, 1, 0), a);
  EXPECT_NE(HaltonPoints(lo, hi, 50, 1, 1), a);
}

TEST(Halving, FindsTheOptimumWithFewerStepsThanFullTrainings) {
  FakeObjective fake;
  TuneOptions o = Options(Schedule::kHalving, 15);
  o.stop_success_rate = 2;  // never: spend the budget
  TuneSummary s = Tune(TwoWeights(), std::ref(fake), o);
  ASSERT_TRUE(s.ok()) << s.termination << ": " << s.message;
  EXPECT_EQ(s.schedule, "halving");
  EXPECT_EQ(s.rung_steps, (std::vector<int64_t>{100, 300, 900}));
  // the untuned reward first, at the shortest length
  EXPECT_EQ(s.history.front().values, (std::vector<double>{5.0, 6.0}));
  EXPECT_EQ(s.history.front().steps, 100);
  EXPECT_FALSE(s.history.front().full);
  // the budget holds, and most trainings were short
  EXPECT_LE(s.search_steps(), 15 * kFull);
  int full = 0;
  for (const Evaluation& e : s.history) {
    full += e.full ? 1 : 0;
    EXPECT_EQ(e.steps, s.rung_steps[e.rung]);
  }
  EXPECT_GE(full, 3);
  EXPECT_GT(s.evaluations(), 3 * full);
  // the incumbent is a full-length evaluation near the optimum (distance 20, spin 0.8)
  ASSERT_GE(s.incumbent, 0);
  const Evaluation& best = s.history[s.incumbent];
  EXPECT_TRUE(best.full);
  EXPECT_GT(best.outcome.success_rate, 0.8);
  // against the full schedule with the same budget
  FakeObjective fake_full;
  TuneOptions f = Options(Schedule::kFull, 15);
  f.stop_success_rate = 2;
  TuneSummary sf = Tune(TwoWeights(), std::ref(fake_full), f);
  EXPECT_GE(best.objective, sf.history[sf.incumbent].objective - 0.05);
  // held-out: both at full length, counted apart
  EXPECT_EQ(s.heldout_steps, 2 * kFull);
  EXPECT_EQ(fake.lengths.back(), kFull);
  EXPECT_EQ(fake.calls.back().train_seed, o.heldout_seeds.train_seed);
  const nlohmann::json j = s.ToJson();
  EXPECT_EQ(j["search_training_steps"], s.search_steps());
  EXPECT_EQ(j["total_training_steps"], s.search_steps() + 2 * kFull);
  EXPECT_EQ(j["history"].size(), s.history.size());
  EXPECT_EQ(j["rung_steps"].size(), 3u);
  EXPECT_NE(s.BriefReport().find("at full length"), std::string::npos);
}

// Success flat at 0 % everywhere: the robustness alone must move both
// schedules off the untuned point, towards the optimum.
TEST(Tune, AFlatSuccessRateStillMovesTheSearch) {
  auto flat = [](const std::vector<double>& v, const Seeds&, int64_t steps) {
    const double d = std::log10(v[0] / 20.0), w = std::log10(v[1] / 0.8);
    Outcome o;
    o.ok = true;
    o.success_rate = 0;
    o.robustness = -0.3 - 0.2 * (d * d + w * w);  // from -0.6 at the start to -0.3
    o.steps = steps;
    return o;
  };
  for (Schedule schedule : {Schedule::kFull, Schedule::kHalving}) {
    TuneOptions o = Options(schedule, 15);
    o.heldout = false;
    TuneSummary s = Tune(TwoWeights(), flat, o);
    ASSERT_TRUE(s.ok()) << s.termination << ": " << s.message;
    ASSERT_GE(s.incumbent, 0);
    const Evaluation& best = s.history[s.incumbent];
    EXPECT_GT(best.outcome.robustness, s.history.front().outcome.robustness + 0.1)
        << ToString(schedule);
    EXPECT_GT(best.objective, s.history.front().objective) << ToString(schedule);
  }
}

// The history without its clock readings: what must not depend on how the
// evaluations were batched.
nlohmann::json Deterministic(const TuneSummary& s) {
  nlohmann::json j = s.ToJson();
  j.erase("wall_seconds");
  for (nlohmann::json& h : j["history"]) h.erase("seconds");
  return j;
}

// The same search in batches (as the ranks of mpirun run them) gives the
// summary of the one-at-a-time search: halving with whole rungs at once,
// with a target reached inside a rung, the full schedule, and two seeds per
// point; the batches are what tune.h says.
TEST(TuneBatch, BatchesGiveTheSummaryOfOneAtATime) {
  for (const double target : {1.0, 0.3}) {
    for (Schedule schedule : {Schedule::kHalving, Schedule::kFull}) {
      for (int seeds : {1, 2}) {
        TuneOptions o = Options(schedule, 15);
        o.stop_success_rate = target;
        o.seeds_per_point = seeds;
        FakeObjective one;
        const TuneSummary sequential = Tune(TwoWeights(), std::ref(one), o);
        FakeObjective fake;
        std::vector<size_t> sizes;
        BatchObjective batch = [&](const std::vector<Request>& requests) {
          sizes.push_back(requests.size());
          std::vector<Outcome> out;
          for (const Request& r : requests) out.push_back(fake(r.values, r.seeds, r.steps));
          return out;
        };
        const TuneSummary batched = TuneBatch(TwoWeights(), batch, o);
        const std::string what = ToString(schedule) + ", target " + std::to_string(target) +
                                 ", seeds " + std::to_string(seeds);
        ASSERT_TRUE(batched.ok()) << what << ": " << batched.message;
        EXPECT_EQ(Deterministic(batched), Deterministic(sequential)) << what;
        const size_t largest = *std::max_element(sizes.begin(), sizes.end());
        if (schedule == Schedule::kHalving) {
          EXPECT_GT(largest, static_cast<size_t>(2 * seeds)) << what;  // a rung at once
        } else {
          // NLopt asks for one point at a time; the held-out pair comes together
          EXPECT_EQ(largest, static_cast<size_t>(2 * seeds)) << what;
        }
        // seed k trains with train_seed + k, the same initial states
        for (size_t i = 0; i < fake.calls.size(); ++i) {
          EXPECT_TRUE(
              fake.calls[i].train_seed == 1 || fake.calls[i].train_seed == 7 ||
              (seeds == 2 && (fake.calls[i].train_seed == 2 || fake.calls[i].train_seed == 8)))
              << fake.calls[i].train_seed;
        }
      }
    }
  }
}

// The full schedule of every algorithm, one and two seeds per point, a
// target inside the budget or not: what the search did before multi-starts
// (tests/tuner/golden/full_schedule.json, written by that version of the
// tuner with REWARDC_UPDATE_GOLDEN=1). One start (the default) must keep
// giving it, to the byte.
TEST(TuneBatch, OneStartIsTheSearchOfBeforeMultiStarts) {
  nlohmann::json all = nlohmann::json::object();
  for (Algorithm a : {Algorithm::kBobyqa, Algorithm::kSbplx, Algorithm::kCobyla, Algorithm::kCrs2,
                      Algorithm::kEsch}) {
    for (int seeds : {1, 2}) {
      for (const double target : {1.0, 0.5}) {
        TuneOptions o = Options(Schedule::kFull, 20);
        o.search.algorithm = a;
        o.seeds_per_point = seeds;
        o.stop_success_rate = target;
        FakeObjective fake;
        all[ToString(a) + " seeds " + std::to_string(seeds) + " target " + std::to_string(target)] =
            Deterministic(Tune(TwoWeights(), std::ref(fake), o));
      }
    }
  }
  const std::string path =
      std::string(REWARDC_SOURCE_DIR) + "/tests/tuner/golden/full_schedule.json";
  if (const char* update = std::getenv("REWARDC_UPDATE_GOLDEN"); update && *update == '1')
    std::ofstream(path, std::ios::binary) << all.dump(1) << "\n";
  base::Expected<std::string> golden = base::ReadFile(path);
  ASSERT_TRUE(golden) << path;
  // one known change: CRS2 may call the objective again after it was told
  // to stop; the search before trained that point, dropped it and said
  // "budget spent". Now it trains nothing more and says the target was
  // reached (the history is the same)
  nlohmann::json expected = nlohmann::json::parse(*golden);
  nlohmann::json& crs2 = expected["crs2 seeds 1 target 0.500000"];
  ASSERT_EQ(crs2["termination"], "max_evaluations");
  crs2["termination"] = "target_reached";
  crs2["message"] = "an evaluation reached 50 % success";
  EXPECT_EQ(all.dump(1), expected.dump(1));
}

// The search coordinates of TwoWeights: start point and box.
struct Box {
  std::vector<double> x0, lower, upper;
};
Box SearchBox(const std::vector<TunableParam>& params) {
  Box b;
  for (const TunableParam& p : params) {
    b.x0.push_back(ToSearch(p, p.original));
    b.lower.push_back(SearchLower(p));
    b.upper.push_back(SearchUpper(p));
  }
  return b;
}

// A batch objective over FakeObjective that records each batch's size; the
// points in `failing` fail (as a non-finite training does).
struct FakeBatch {
  FakeObjective fake;
  std::vector<size_t> sizes;
  std::vector<std::vector<double>> failing;
  std::vector<Outcome> operator()(const std::vector<Request>& requests) {
    sizes.push_back(requests.size());
    std::vector<Outcome> out;
    for (const Request& r : requests) {
      Outcome o = fake(r.values, r.seeds, r.steps);
      if (std::find(failing.begin(), failing.end(), r.values) != failing.end()) {
        o.ok = false;
        o.error = "3 non-finite rewards during training";
      }
      out.push_back(o);
    }
    return out;
  }
};

// Multi-starts: three NLopt searches in lock-step give, batched (a round's
// points x seeds at once), the summary of evaluating one point at a time;
// several points go in one batch; the starts differ as MultiStart says.
TEST(MultiStart, BatchedGivesTheSummaryOfOneAtATime) {
  for (Algorithm a : {Algorithm::kBobyqa, Algorithm::kCrs2, Algorithm::kEsch}) {
    for (int seeds : {1, 2}) {
      for (const double target : {1.0, 0.5}) {
        TuneOptions o = Options(Schedule::kFull, 24);
        o.search.algorithm = a;
        o.seeds_per_point = seeds;
        o.stop_success_rate = target;
        o.starts = 3;
        const std::string what =
            ToString(a) + ", seeds " + std::to_string(seeds) + ", target " + std::to_string(target);
        FakeObjective one;
        const TuneSummary sequential = Tune(TwoWeights(), std::ref(one), o);
        FakeBatch batch;
        const TuneSummary batched = TuneBatch(TwoWeights(), std::ref(batch), o);
        ASSERT_TRUE(batched.ok()) << what << ": " << batched.message;
        EXPECT_EQ(Deterministic(batched), Deterministic(sequential)) << what;
        // and again: nothing depends on the threads' timing
        FakeBatch again;
        EXPECT_EQ(Deterministic(TuneBatch(TwoWeights(), std::ref(again), o)),
                  Deterministic(batched))
            << what;
        if (target == 1.0) {
          // a round of three starts is one batch (the held-out pair too)
          EXPECT_EQ(*std::max_element(batch.sizes.begin(), batch.sizes.end()),
                    static_cast<size_t>(3 * seeds))
              << what;
          std::set<int> starts;
          for (const Evaluation& e : batched.history) starts.insert(e.start);
          EXPECT_EQ(starts, (std::set<int>{0, 1, 2})) << what;
          const nlohmann::json j = batched.ToJson();
          EXPECT_EQ(j["starts"], 3);
          EXPECT_EQ(j["start_results"].size(), 3u);
          EXPECT_TRUE(j["history"][0].contains("start"));
        }
      }
    }
    // the starts: 0 is the one-start search; local algorithms move the
    // point, global ones the seed
    TuneOptions o = Options(Schedule::kFull, 24);
    o.search.algorithm = a;
    const Box box = SearchBox(TwoWeights());
    const StartPoint s0 = MultiStart(box.x0, box.lower, box.upper, o, 0);
    const StartPoint s1 = MultiStart(box.x0, box.lower, box.upper, o, 1);
    const StartPoint s2 = MultiStart(box.x0, box.lower, box.upper, o, 2);
    EXPECT_EQ(s0.x0, box.x0);
    EXPECT_EQ(s0.options.seed, o.search.seed);
    EXPECT_NE(s1.options.seed, s2.options.seed);
    if (a == Algorithm::kBobyqa) {
      EXPECT_NE(s1.x0, box.x0);
      EXPECT_NE(s1.x0, s2.x0);
      for (const StartPoint* s : {&s1, &s2}) {
        for (size_t i = 0; i < box.x0.size(); ++i) {
          EXPECT_GE(s->x0[i], box.lower[i]);
          EXPECT_LE(s->x0[i], box.upper[i]);
          // the first step fits: BOBYQA starts where it was told
          const double range = box.upper[i] - box.lower[i];
          EXPECT_LE(s->options.initial_step * range, s->x0[i] - box.lower[i] + 1e-12);
          EXPECT_LE(s->options.initial_step * range, box.upper[i] - s->x0[i] + 1e-12);
        }
      }
    } else {
      EXPECT_EQ(s1.x0, box.x0);
    }
    EXPECT_EQ(MultiStart(box.x0, box.lower, box.upper, o, 2).x0, s2.x0);  // the same again
  }
}

// Each search of a lock-step multi-start is the search it would be alone
// (NLopt from its start, the objective's values), and an evaluation that
// fails is the worst value of the search that asked for it only: start 1's
// first point fails, starts 0 and 2 end as they do alone.
TEST(MultiStart, EachStartIsItsSearchAloneAndAFailureStaysInIt) {
  const std::vector<TunableParam> params = TwoWeights();
  const Box box = SearchBox(params);
  TuneOptions o = Options(Schedule::kFull, 400);  // more than the searches use
  o.starts = 3;
  o.heldout = false;
  o.stop_success_rate = 2;  // never: each search ends on its own
  const auto values_of = [&](const std::vector<double>& x) {
    std::vector<double> v;
    for (size_t i = 0; i < x.size(); ++i) v.push_back(ToValue(params[i], x[i]));
    return v;
  };
  FakeBatch batch;
  batch.failing = {values_of(MultiStart(box.x0, box.lower, box.upper, o, 1).x0)};
  const TuneSummary s = TuneBatch(params, std::ref(batch), o);
  ASSERT_TRUE(s.ok()) << s.termination << ": " << s.message;
  ASSERT_EQ(s.start_searches.size(), 3u);
  // the untuned point (start 0's first), then start 1's failed first point
  ASSERT_GE(s.history.size(), 3u);
  EXPECT_EQ(s.history[1].start, 1);
  EXPECT_FALSE(s.history[1].outcome.ok);
  EXPECT_EQ(s.history[1].objective, kFailedObjective);
  EXPECT_TRUE(s.history[2].outcome.ok);
  EXPECT_EQ(s.history[2].start, 2);
  int failed = 0;
  for (const Evaluation& e : s.history) failed += e.outcome.ok ? 0 : 1;
  EXPECT_EQ(failed, 1);
  for (int k = 0; k < 3; ++k) {
    StartPoint start = MultiStart(box.x0, box.lower, box.upper, o, k);
    start.options.max_evaluations = 4 * 400 + 10;
    FakeObjective fake;
    const SearchFunction alone = [&](const std::vector<double>& x, bool* stop) {
      *stop = false;
      const std::vector<double> v = values_of(x);
      Outcome out = fake(v, o.search_seeds, kFull);
      if (std::find(batch.failing.begin(), batch.failing.end(), v) != batch.failing.end())
        out.ok = false;
      return -ObjectiveValue(out, o.robustness_weight);
    };
    const SearchSummary solo = Minimize(alone, start.x0, box.lower, box.upper, start.options);
    const SearchSummary& mine = s.start_searches[k];
    EXPECT_EQ(ToString(mine.termination), ToString(solo.termination)) << "start " << k;
    EXPECT_EQ(mine.evaluations, solo.evaluations) << "start " << k;
    EXPECT_EQ(mine.best_value, solo.best_value) << "start " << k;
    EXPECT_EQ(mine.best_x, solo.best_x) << "start " << k;
  }
  // the incumbent: the best over starts, ties to the lower start
  for (const Evaluation& e : s.history) {
    EXPECT_LE(e.objective, s.history[s.incumbent].objective);
    if (e.objective == s.history[s.incumbent].objective &&
        e.outcome.robustness == s.history[s.incumbent].outcome.robustness) {
      EXPECT_GE(e.start, s.history[s.incumbent].start);
    }
  }
}

TEST(MultiStart, NeedsTheFullScheduleAndAtMost64) {
  FakeObjective fake;
  TuneOptions o = Options(Schedule::kHalving, 10);
  o.starts = 2;
  TuneSummary s = Tune(TwoWeights(), std::ref(fake), o);
  EXPECT_EQ(s.termination, "invalid_options");
  EXPECT_NE(s.message.find("full schedule"), std::string::npos) << s.message;
  o.schedule = Schedule::kFull;
  o.starts = 65;
  EXPECT_EQ(Tune(TwoWeights(), std::ref(fake), o).termination, "invalid_options");
  EXPECT_TRUE(fake.calls.empty());
}

// Two seeds per point: the point scores their mean, costs two trainings,
// and fails when one of them fails.
TEST(TuneBatch, SeedsOfAPointAreAveragedAndEachCounts) {
  TuneOptions o = Options(Schedule::kFull, 6);
  o.seeds_per_point = 2;
  o.heldout = false;
  BatchObjective batch = [](const std::vector<Request>& requests) {
    std::vector<Outcome> out;
    for (const Request& r : requests) {
      Outcome x;
      // seed 2 fails off the start point
      x.ok = r.seeds.train_seed != 2 || r.values == std::vector<double>{5.0, 6.0};
      if (!x.ok) x.error = "diverged";
      x.success_rate = r.seeds.train_seed == 1 ? 0.5 : 0.7;
      x.steps = r.steps;
      out.push_back(x);
    }
    return out;
  };
  const TuneSummary s = TuneBatch(TwoWeights(), batch, o);
  ASSERT_GE(s.evaluations(), 2);
  EXPECT_LE(s.evaluations(), 3);  // 6 trainings of budget, 2 per point
  EXPECT_DOUBLE_EQ(s.history[0].outcome.success_rate, 0.6);
  EXPECT_EQ(s.history[0].steps, 2 * kFull);
  EXPECT_FALSE(s.history[1].outcome.ok);
  EXPECT_NE(s.history[1].outcome.error.find("training seed 2: diverged"), std::string::npos)
      << s.history[1].outcome.error;
  EXPECT_EQ(s.search_steps(), 2 * kFull * s.evaluations());
}

}  // namespace
}  // namespace rewardc::tuner
