// The STL monitor: hand-computed verdicts on short traces, the end-of-trace
// rule, decision times, and a seeded comparison with a direct O(T * w)
// evaluation of the definitions.
#include "runtime/stl.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace rewardc::runtime {
namespace {

constexpr double kDt = 0.1;

// Monitors f on one or more signals given as rows.
StlResult Monitor(const StlFormula& f, const std::vector<std::vector<double>>& rows,
                  double dt = kDt) {
  std::vector<double> values;
  for (const auto& row : rows) values.insert(values.end(), row.begin(), row.end());
  StlWorkspace ws;
  const StlTrace trace{.values = values,
                       .num_signals = static_cast<int>(rows.size()),
                       .length = static_cast<int>(rows[0].size()),
                       .dt = dt};
  EXPECT_TRUE(ValidateStl(f, trace.num_signals).ok());
  return MonitorStl(f, trace, &ws);
}

const std::vector<double> kWave = {1.0, 0.5, -0.2, 0.3, 2.0};

TEST(StlTest, PredicateIsItsSignalAtStepZero) {
  StlFormula f;
  AddPredicate(&f, 0);
  const StlResult r = Monitor(f, {kWave});
  EXPECT_TRUE(r.satisfied);
  EXPECT_EQ(r.robustness, 1.0);
  EXPECT_EQ(r.worst_step, 0);
  EXPECT_EQ(r.worst_signal, 0);
}

TEST(StlTest, AlwaysTakesTheWindowMinimum) {
  StlFormula f;
  AddAlways(&f, 0.0, 0.3, AddPredicate(&f, 0));  // steps 0..3
  const StlResult r = Monitor(f, {kWave});
  EXPECT_FALSE(r.satisfied);
  EXPECT_EQ(r.robustness, -0.2);
  EXPECT_EQ(r.worst_step, 2);
  EXPECT_DOUBLE_EQ(r.worst_time, 0.2);
  EXPECT_EQ(r.decision_step, 2);  // first violating step
}

TEST(StlTest, EventuallyTakesTheWindowMaximum) {
  StlFormula f;
  AddEventually(&f, 0.1, 0.2, AddPredicate(&f, 0));  // steps 1..2
  const StlResult r = Monitor(f, {kWave});
  EXPECT_TRUE(r.satisfied);
  EXPECT_EQ(r.robustness, 0.5);
  EXPECT_EQ(r.worst_step, 1);
  EXPECT_EQ(r.decision_step, 1);  // first satisfying step
}

TEST(StlTest, NegationFlipsTheSign) {
  StlFormula f;
  AddNot(&f, AddAlways(&f, 0.0, 0.3, AddPredicate(&f, 0)));
  const StlResult r = Monitor(f, {kWave});
  EXPECT_TRUE(r.satisfied);
  EXPECT_EQ(r.robustness, 0.2);
  EXPECT_EQ(r.worst_step, 2);
}

TEST(StlTest, BooleanConnectives) {
  const std::vector<double> a = {0.4, -1.0}, b = {-0.3, 2.0};
  {
    StlFormula f;
    AddAnd(&f, AddPredicate(&f, 0), AddPredicate(&f, 1));
    const StlResult r = Monitor(f, {a, b});
    EXPECT_FALSE(r.satisfied);
    EXPECT_EQ(r.robustness, -0.3);
    EXPECT_EQ(r.worst_signal, 1);
  }
  {
    StlFormula f;
    AddOr(&f, AddPredicate(&f, 0), AddPredicate(&f, 1));
    const StlResult r = Monitor(f, {a, b});
    EXPECT_TRUE(r.satisfied);
    EXPECT_EQ(r.robustness, 0.4);
    EXPECT_EQ(r.worst_signal, 0);
  }
  {
    StlFormula f;  // a implies b = max(-a, b) = max(-0.4, -0.3)
    AddImplies(&f, AddPredicate(&f, 0), AddPredicate(&f, 1));
    const StlResult r = Monitor(f, {a, b});
    EXPECT_FALSE(r.satisfied);
    EXPECT_EQ(r.robustness, -0.3);
  }
  {
    StlFormula f;  // always(a implies b) over both steps: min(-0.3, max(1, 2)) = -0.3
    AddAlways(&f, 0, 1, AddImplies(&f, AddPredicate(&f, 0), AddPredicate(&f, 1)));
    EXPECT_EQ(Monitor(f, {a, b}).robustness, -0.3);
  }
}

TEST(StlTest, NestedOperatorsMatchHandComputation) {
  // always[0, 0.2] eventually[0, 0.1] s: e(k) = max(s(k), s(k+1)) =
  // {1, 0.5, 0.3, 2, 2}; the outer min over steps 0..2 is 0.3 from step 3.
  StlFormula f;
  AddAlways(&f, 0.0, 0.2, AddEventually(&f, 0.0, 0.1, AddPredicate(&f, 0)));
  const StlResult r = Monitor(f, {kWave});
  EXPECT_TRUE(r.satisfied);
  EXPECT_EQ(r.robustness, 0.3);
  EXPECT_EQ(r.worst_step, 3);
}

TEST(StlTest, WindowsPastTheEndAreCutAtTheLastStep) {
  {
    StlFormula f;  // asks for 30 s of a 0.4 s trace: all five samples count
    AddEventually(&f, 0.0, 30.0, AddPredicate(&f, 0));
    const StlResult r = Monitor(f, {kWave});
    EXPECT_EQ(r.robustness, 2.0);
    EXPECT_EQ(r.worst_step, 4);
  }
  {
    StlFormula f;  // starts after the trace ends: judged on the last sample
    AddAlways(&f, 1.0, 30.0, AddPredicate(&f, 0));
    const StlResult r = Monitor(f, {{1.0, 0.5, -0.2, 0.3, -0.7}});
    EXPECT_FALSE(r.satisfied);
    EXPECT_EQ(r.robustness, -0.7);
    EXPECT_EQ(r.worst_step, 4);
  }
  {
    StlFormula f;  // the unbounded end of a window (infinity) is allowed
    AddAlways(&f, 0.0, std::numeric_limits<double>::infinity(), AddPredicate(&f, 0));
    EXPECT_EQ(Monitor(f, {kWave}).robustness, -0.2);
  }
}

TEST(StlTest, ViolatedEventuallyIsDecidedAtTheWindowEnd) {
  StlFormula f;
  AddEventually(&f, 0.0, 0.2, AddPredicate(&f, 0));
  const StlResult r = Monitor(f, {{-3.0, -1.0, -2.0, 5.0, 5.0}});
  EXPECT_FALSE(r.satisfied);
  EXPECT_EQ(r.robustness, -1.0);
  EXPECT_EQ(r.worst_step, 1);     // closest approach
  EXPECT_EQ(r.decision_step, 2);  // known only when the window closes
}

TEST(StlTest, OpenWindowsAreDecidedAtTheirNominalEnd) {
  // the trace stops at step 4 while the windows run to step 70
  StlFormula ev;
  AddEventually(&ev, 0.0, 7.0, AddPredicate(&ev, 0));
  const StlResult missed = Monitor(ev, {{-3.0, -1.0, -2.0, -5.0, -4.0}});
  EXPECT_FALSE(missed.satisfied);
  EXPECT_EQ(missed.decision_step, 70);
  StlFormula al;
  AddAlways(&al, 0.0, 7.0, AddPredicate(&al, 0));
  EXPECT_EQ(Monitor(al, {kWave}).decision_step, 2);  // violated inside the trace
  const StlResult held = Monitor(al, {{1.0, 1.0, 1.0}});
  EXPECT_TRUE(held.satisfied);
  EXPECT_EQ(held.decision_step, 70);
}

TEST(StlTest, ConjunctionIsDecidedByTheFirstFailure) {
  // always s0 fails at step 3, always s1 at step 1
  StlFormula f;
  const int g0 = AddAlways(&f, 0, 10, AddPredicate(&f, 0));
  const int g1 = AddAlways(&f, 0, 10, AddPredicate(&f, 1));
  AddAnd(&f, g0, g1);
  const StlResult r = Monitor(f, {{1, 1, 1, -5, 1}, {1, -0.1, 1, 1, 1}});
  EXPECT_FALSE(r.satisfied);
  EXPECT_EQ(r.robustness, -5.0);
  EXPECT_EQ(r.worst_step, 3);
  EXPECT_EQ(r.decision_step, 1);
}

TEST(StlTest, UntilMatchesHandComputation) {
  // a until[0, 0.3] b: candidates j = 0..3 of min(b(j), min a over [0, j))
  //   j=0: b=-1                      -> -1
  //   j=1: min(b=-0.5, a0=2)          -> -0.5
  //   j=2: min(b=0.6, a0, a1=0.4)     -> 0.4
  //   j=3: min(b=3, a0, a1, a2=-0.1)  -> -0.1
  // max = 0.4 (from a at step 1)
  const std::vector<double> a = {2.0, 0.4, -0.1, 1.0, 1.0};
  const std::vector<double> b = {-1.0, -0.5, 0.6, 3.0, -2.0};
  StlFormula f;
  AddUntil(&f, AddPredicate(&f, 0), 0.0, 0.3, AddPredicate(&f, 1));
  const StlResult r = Monitor(f, {a, b});
  EXPECT_TRUE(r.satisfied);
  EXPECT_EQ(r.robustness, 0.4);
  EXPECT_EQ(r.worst_step, 1);
  EXPECT_EQ(r.worst_signal, 0);
  // with the window starting at 0.3 s only j = 3 counts: -0.1
  StlFormula late;
  AddUntil(&late, AddPredicate(&late, 0), 0.3, 0.3, AddPredicate(&late, 1));
  EXPECT_EQ(Monitor(late, {a, b}).robustness, -0.1);
}

TEST(StlTest, NanSignalIsAViolation) {
  StlFormula f;
  AddAlways(&f, 0, 1, AddPredicate(&f, 0));
  const StlResult r = Monitor(f, {{1.0, std::nan(""), 1.0}});
  EXPECT_FALSE(r.satisfied);
  EXPECT_EQ(r.robustness, -std::numeric_limits<double>::infinity());
  EXPECT_EQ(r.worst_step, 1);
}

TEST(StlTest, ZeroRobustnessKeepsTheBooleanVerdict) {
  StlFormula holds, fails;
  AddPredicate(&holds, 0);
  AddNot(&fails, AddPredicate(&fails, 0));
  EXPECT_TRUE(Monitor(holds, {{0.0}}).satisfied);
  EXPECT_FALSE(Monitor(fails, {{0.0}}).satisfied);
}

TEST(StlTest, WindowStepsRoundTowardsTheInside) {
  EXPECT_EQ(StlWindowEndSteps(7.0, 0.01), 700);
  EXPECT_EQ(StlWindowStartSteps(0.8, 0.01), 80);
  EXPECT_EQ(StlWindowStartSteps(0.015, 0.01), 2);
  EXPECT_EQ(StlWindowEndSteps(0.015, 0.01), 1);
}

TEST(StlTest, ValidateReportsMalformedFormulas) {
  StlFormula empty;
  EXPECT_FALSE(ValidateStl(empty, 1).ok());
  StlFormula bad_signal;
  AddPredicate(&bad_signal, 3);
  EXPECT_FALSE(ValidateStl(bad_signal, 2).ok());
  StlFormula forward;
  forward.nodes.push_back({.op = StlOp::kNot, .left = 1});
  forward.nodes.push_back({.op = StlOp::kPredicate, .signal = 0});
  forward.root = 0;
  EXPECT_FALSE(ValidateStl(forward, 1).ok());
  StlFormula reversed;
  AddAlways(&reversed, 2.0, 1.0, AddPredicate(&reversed, 0));
  EXPECT_FALSE(ValidateStl(reversed, 1).ok());
  StlFormula good;
  AddAlways(&good, 0.0, 7.0, AddAnd(&good, AddPredicate(&good, 0), AddPredicate(&good, 1)));
  EXPECT_TRUE(ValidateStl(good, 2).ok());
  EXPECT_EQ(StlSignalCount(good), 2);
}

TEST(StlTest, DumpWritesTheFormula) {
  StlFormula f;
  AddAlways(&f, 0, 7, AddAnd(&f, AddPredicate(&f, 0), AddNot(&f, AddPredicate(&f, 1))));
  EXPECT_EQ(DumpStl(f), "always[0, 7]((s0 >= 0) and not (s1 >= 0))");
  StlFormula u;
  AddUntil(&u, AddPredicate(&u, 0), 0.5, 2, AddPredicate(&u, 1));
  EXPECT_EQ(DumpStl(u), "(s0 >= 0) until[0.5, 2] (s1 >= 0)");
}

// --- a direct evaluation of the definitions, for comparison ---------------

struct Naive {
  double value;
  bool holds;
};

// The value of node id at step k, straight from the definitions with the
// trace held at its last sample. O(T * w) per node and step; only for tests.
Naive NaiveAt(const StlFormula& f, int id, const std::vector<std::vector<double>>& s, int k,
              double dt) {
  const int n = static_cast<int>(s[0].size());
  const StlNode& node = f.nodes[id];
  const auto clamp = [n](int64_t j) { return static_cast<int>(std::min<int64_t>(j, n - 1)); };
  switch (node.op) {
    case StlOp::kPredicate: {
      const double x = s[node.signal][clamp(k)];
      return {std::isnan(x) ? -INFINITY : x, x >= 0.0};
    }
    case StlOp::kNot: {
      const Naive a = NaiveAt(f, node.left, s, k, dt);
      return {-a.value, !a.holds};
    }
    case StlOp::kAnd:
    case StlOp::kOr:
    case StlOp::kImplies: {
      Naive a = NaiveAt(f, node.left, s, k, dt);
      const Naive b = NaiveAt(f, node.right, s, k, dt);
      if (node.op == StlOp::kAnd) return {std::min(a.value, b.value), a.holds && b.holds};
      if (node.op == StlOp::kImplies) a = {-a.value, !a.holds};
      return {std::max(a.value, b.value), a.holds || b.holds};
    }
    case StlOp::kAlways:
    case StlOp::kEventually: {
      const int lo = StlWindowStartSteps(node.lo, dt);
      const int hi = std::max(lo, StlWindowEndSteps(node.hi, dt));
      const bool is_min = node.op == StlOp::kAlways;
      Naive acc{is_min ? INFINITY : -INFINITY, is_min};
      // beyond the last step every sample equals the last one
      const int64_t end = std::min<int64_t>(int64_t{k} + hi, std::max<int64_t>(k + lo, n - 1));
      for (int64_t j = k + lo; j <= end; ++j) {
        const Naive a = NaiveAt(f, node.left, s, clamp(j), dt);
        acc = is_min ? Naive{std::min(acc.value, a.value), acc.holds && a.holds}
                     : Naive{std::max(acc.value, a.value), acc.holds || a.holds};
      }
      return acc;
    }
    case StlOp::kUntil: {
      const int lo = StlWindowStartSteps(node.lo, dt);
      const int hi = std::max(lo, StlWindowEndSteps(node.hi, dt));
      Naive acc{-INFINITY, false};
      // candidates past step n only repeat the one at n (all of a seen, b held)
      const int64_t end = std::min<int64_t>(int64_t{k} + hi, std::max<int64_t>(k + lo, n));
      for (int64_t j = k + lo; j <= end; ++j) {
        Naive c = NaiveAt(f, node.right, s, clamp(j), dt);
        for (int64_t i = k; i < j; ++i) {
          const Naive a = NaiveAt(f, node.left, s, clamp(i), dt);
          c = {std::min(c.value, a.value), c.holds && a.holds};
        }
        acc = {std::max(acc.value, c.value), acc.holds || c.holds};
      }
      return acc;
    }
  }
  return {0.0, false};
}

// A random formula of at most `depth` levels over num_signals predicates.
int RandomNode(StlFormula* f, std::mt19937_64& rng, int depth, int num_signals) {
  std::uniform_int_distribution<int> pick(0, depth <= 0 ? 0 : 7);
  std::uniform_real_distribution<double> bound(0.0, 1.2);
  const int kind = pick(rng);
  const auto window = [&](double* lo, double* hi) {
    const double a = std::round(bound(rng) * 10.0) / 10.0, b = std::round(bound(rng) * 10.0) / 10.0;
    *lo = std::min(a, b);
    *hi = std::max(a, b);
  };
  double lo = 0, hi = 0;
  switch (kind) {
    case 0: return AddPredicate(f, std::uniform_int_distribution<int>(0, num_signals - 1)(rng));
    case 1: return AddNot(f, RandomNode(f, rng, depth - 1, num_signals));
    case 2: {
      const int a = RandomNode(f, rng, depth - 1, num_signals);
      return AddAnd(f, a, RandomNode(f, rng, depth - 1, num_signals));
    }
    case 3: {
      const int a = RandomNode(f, rng, depth - 1, num_signals);
      return AddOr(f, a, RandomNode(f, rng, depth - 1, num_signals));
    }
    case 4: {
      const int a = RandomNode(f, rng, depth - 1, num_signals);
      return AddImplies(f, a, RandomNode(f, rng, depth - 1, num_signals));
    }
    case 5:
      window(&lo, &hi);
      return AddAlways(f, lo, hi, RandomNode(f, rng, depth - 1, num_signals));
    case 6:
      window(&lo, &hi);
      return AddEventually(f, lo, hi, RandomNode(f, rng, depth - 1, num_signals));
    default: {
      window(&lo, &hi);
      const int a = RandomNode(f, rng, depth - 1, num_signals);
      return AddUntil(f, a, lo, hi, RandomNode(f, rng, depth - 1, num_signals));
    }
  }
}

TEST(StlPropertyTest, MatchesTheDirectEvaluationAndTheSignOfRobustness) {
  std::mt19937_64 rng(20230915);
  constexpr int kSignals = 3;
  StlWorkspace ws;  // reused on purpose: stale contents must not matter
  int satisfied = 0, violated = 0;
  for (int round = 0; round < 400; ++round) {
    StlFormula f;
    RandomNode(&f, rng, 4, kSignals);
    ASSERT_TRUE(ValidateStl(f, kSignals).ok());
    const int length = std::uniform_int_distribution<int>(1, 14)(rng);
    std::vector<std::vector<double>> rows(kSignals, std::vector<double>(length));
    std::uniform_int_distribution<int> level(-4, 4);
    for (auto& row : rows) {
      for (double& x : row) x = level(rng) * 0.25;  // coarse values make ties and zeros common
    }
    std::vector<double> values;
    for (const auto& row : rows) values.insert(values.end(), row.begin(), row.end());
    const StlResult r = MonitorStl(
        f, {.values = values, .num_signals = kSignals, .length = length, .dt = kDt}, &ws);
    const Naive want = NaiveAt(f, f.root, rows, 0, kDt);
    ASSERT_EQ(r.robustness, want.value) << DumpStl(f) << " length " << length;
    ASSERT_EQ(r.satisfied, want.holds) << DumpStl(f) << " length " << length;
    if (r.robustness > 0) {
      EXPECT_TRUE(r.satisfied) << DumpStl(f);
    }
    if (r.robustness < 0) {
      EXPECT_FALSE(r.satisfied) << DumpStl(f);
    }
    // the reported sample really carries the robustness (up to sign)
    ASSERT_GE(r.worst_signal, 0);
    ASSERT_LT(r.worst_step, length);
    EXPECT_EQ(std::abs(rows[r.worst_signal][r.worst_step]), std::abs(r.robustness)) << DumpStl(f);
    EXPECT_GE(r.decision_step, 0);
    (r.satisfied ? satisfied : violated)++;
  }
  // both verdicts are exercised
  EXPECT_GT(satisfied, 40);
  EXPECT_GT(violated, 40);
}

TEST(StlPropertyTest, LongTracesMatchTheDirectEvaluation) {
  // windows of hundreds of steps on a 3000-step trace, checked at step 0
  std::mt19937_64 rng(7);
  const int length = 3000;
  std::vector<std::vector<double>> rows(2, std::vector<double>(length));
  std::normal_distribution<double> noise(0.0, 1.0);
  for (auto& row : rows) {
    double x = 0.0;
    for (double& v : row) v = x += 0.1 * noise(rng);  // random walks
  }
  std::vector<double> values;
  for (const auto& row : rows) values.insert(values.end(), row.begin(), row.end());
  StlWorkspace ws;
  StlFormula f;
  const int ev = AddEventually(&f, 0.0, 5.0, AddPredicate(&f, 0));
  AddAlways(&f, 1.0, 20.0, AddOr(&f, ev, AddPredicate(&f, 1)));
  const StlResult r =
      MonitorStl(f, {.values = values, .num_signals = 2, .length = length, .dt = 0.01}, &ws);
  const Naive want = NaiveAt(f, f.root, rows, 0, 0.01);
  EXPECT_EQ(r.robustness, want.value);
  EXPECT_EQ(r.satisfied, want.holds);
}

}  // namespace
}  // namespace rewardc::runtime
