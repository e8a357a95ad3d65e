// Signal temporal logic (STL): a formula tree and an offline monitor.
//
// Consumes: an StlFormula (built by hand or by the compiler's STL parser) and
// one recorded trace per trial: (num_signals x T) real values sampled every
// dt seconds. Produces: for the whole formula at time 0, the boolean verdict,
// the quantitative (space) robustness and the time that decided it.
//
// Predicates. A predicate names one signal; it holds at a step when the
// signal is >= 0, and its robustness there is the signal's value. Whoever
// lowers `x <= 0.2` to a signal writes it as `0.2 - x`; this layer knows no
// comparison operators.
//
// Semantics (Donzé and Maler's robustness, discrete time, step k at k * dt):
//   rho(p, k)                = s_p(k)
//   rho(not a, k)            = -rho(a, k)
//   rho(a and b, k)          = min(rho(a, k), rho(b, k))
//   rho(a or b, k)           = max(rho(a, k), rho(b, k))
//   rho(a implies b, k)      = max(-rho(a, k), rho(b, k))
//   rho(always[lo,hi] a, k)     = min over j in [k + lo, k + hi] of rho(a, j)
//   rho(eventually[lo,hi] a, k) = max over j in [k + lo, k + hi] of rho(a, j)
//   rho(a until[lo,hi] b, k)    = max over j in [k + lo, k + hi] of
//                                 min(rho(b, j), min over i in [k, j) of rho(a, i))
// The boolean verdict uses the same rules on true / false (a predicate is true
// when its signal is >= 0, `not` flips). Robustness > 0 implies the verdict is
// true and < 0 implies false; at exactly 0 only the boolean verdict decides.
//
// Time bounds are seconds. A bound becomes the step range
// [ceil(lo / dt), floor(hi / dt)] (with a 1e-9 relative tolerance, so 7 s at
// 100 Hz is exactly step 700). A window that holds no step after rounding
// (e.g. [0.015, 0.018] at dt = 0.01) shrinks to its start step.
//
// The end of the trace. A recorded trace stops when its episode ends. Windows
// that reach past the last step are cut at the last step; a window that starts
// after the last step sees only the last step. This is the same as extending
// the trace by holding its last sample forever, so every operator has a value
// at every step and no infinities appear: `eventually[0, 30] p` on a 7 s trace
// asks for p within the 7 s recorded, `always[8, 30] p` on the same trace
// judges the final state.
//
// Decision times. Every computed value carries the step it came from:
//   - worst step: the step of the predicate sample whose value is the
//     robustness (ties go to the earlier step). For a violated `always` this
//     is when the violation was deepest; for a violated `eventually`, when the
//     trace came closest to satisfying it.
//   - decision step: the step from which the boolean verdict was settled: for
//     a violated `always`, the first violating step; for a satisfied
//     `eventually`, the first satisfying step; for a violated `eventually` or
//     a satisfied `always`, the end of the window. When that window reaches
//     past the trace, its nominal end is used (the step at which the verdict
//     would have been settled had the trial gone on), so a decision step may
//     lie beyond the last step. Used to tell which goal failed first.
//
// Cost. Each temporal operator is one pass over the trace with a monotone
// deque (Lemire's streaming min/max), so it is O(T) per operator whatever the
// window length, and the deque holds at most window + 1 entries. `until` is
// rewritten with Donzé, Ferrère and Maler's identity into an `always`, an
// `eventually` and an unbounded until computed backwards in one pass.
//
// NaN signal values count as violated predicates with robustness -infinity.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "base/status.h"

namespace rewardc::runtime {

// The kind of an StlNode.
enum class StlOp : uint8_t {
  kPredicate,   // signal >= 0; uses `signal`
  kNot,         // not left
  kAnd,         // left and right
  kOr,          // left or right
  kImplies,     // left implies right
  kAlways,      // always[lo, hi] left
  kEventually,  // eventually[lo, hi] left
  kUntil,       // left until[lo, hi] right
};

// One node of a formula. Children are indices into StlFormula::nodes and
// always precede their parent.
struct StlNode {
  StlOp op = StlOp::kPredicate;
  int signal = -1;  // kPredicate: row of the trace
  int left = -1;    // first operand (unary operators: the only one)
  int right = -1;   // second operand of kAnd, kOr, kImplies, kUntil
  double lo = 0.0;  // temporal operators: window start, seconds after now (>= 0)
  double hi = 0.0;  // temporal operators: window end, seconds (>= lo)
};

// A formula as a flat tree; the last node added is the root unless root is set.
struct StlFormula {
  std::vector<StlNode> nodes{};
  int root = -1;  // index of the root node
};

// Builders: each appends a node, makes it the root and returns its index.
int AddPredicate(StlFormula* f, int signal);
int AddNot(StlFormula* f, int operand);
int AddAnd(StlFormula* f, int left, int right);
int AddOr(StlFormula* f, int left, int right);
int AddImplies(StlFormula* f, int left, int right);
int AddAlways(StlFormula* f, double lo, double hi, int operand);
int AddEventually(StlFormula* f, double lo, double hi, int operand);
int AddUntil(StlFormula* f, int left, double lo, double hi, int right);

// Why a formula is malformed (bad child index, child after its parent,
// negative or reversed bounds, signal outside [0, num_signals)), or Ok when
// it is well formed. Monitor assumes a well-formed formula.
base::Status ValidateStl(const StlFormula& f, int num_signals);

// Text form for logs and tests: `always[0, 7]((s0 >= 0) and (s1 >= 0))`.
std::string DumpStl(const StlFormula& f);

// Number of predicate signals the formula reads: 1 + the largest index used.
int StlSignalCount(const StlFormula& f);

// One trial's recorded signals.
struct StlTrace {
  std::span<const double>
      values{};  // (num_signals x length), row-major: signal s at [s * length + k]
  int num_signals = 0;
  int length = 0;   // samples; >= 1
  double dt = 0.0;  // seconds between samples; > 0
};

// The monitor's verdict on a formula at time 0.
struct StlResult {
  bool satisfied = false;
  double robustness = 0.0;  // > 0: satisfied with margin; < 0: violated by that much
  int worst_step = 0;       // step of the sample that gives the robustness
  int worst_signal = -1;    // predicate signal of that sample
  int decision_step = 0;    // step from which the boolean verdict was settled (may be >= T)
  double worst_time = 0.0;  // worst_step * dt, seconds
  double decision_time = 0.0;
};

// One robustness value and where it came from (the monitor's working form).
struct StlRobustSample {
  double value = 0.0;   // robustness
  int32_t step = 0;     // step of the predicate sample that gives value
  int32_t signal = -1;  // that predicate's signal
};

// One boolean verdict and the step from which it was settled.
struct StlTruthSample {
  uint8_t holds = 0;
  int32_t decided = 0;
};

// Scratch memory reused across calls (grows to the largest trace and formula seen).
struct StlWorkspace {
  std::vector<StlRobustSample> robust{};      // (num_nodes x T) per node and step
  std::vector<StlTruthSample> truth{};        // (num_nodes x T)
  std::vector<StlRobustSample> tmp_robust{};  // (2 x T) intermediate traces of `until`
  std::vector<StlTruthSample> tmp_truth{};    // (2 x T)
  std::vector<int32_t> ring{};                // (window + 1) step indices of the monotone deque
};

// Monitors one trial: evaluates every node over the whole trace, bottom-up,
// and returns the root's verdict at step 0.
StlResult MonitorStl(const StlFormula& f, const StlTrace& trace, StlWorkspace* ws);

// A formula's window bounds in steps for a sample period, as the monitor uses them.
int StlWindowStartSteps(double lo, double dt);
int StlWindowEndSteps(double hi, double dt);

}  // namespace rewardc::runtime
