#include "runtime/stl.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <fmt/format.h>

namespace rewardc::runtime {
namespace {

// Relative slack when turning seconds into steps, so that 7 s / 0.01 s lands
// on step 700 despite rounding in the division.
constexpr double kStepTolerance = 1e-9;
// Window ends are capped here; longer windows are cut at the trace end anyway.
constexpr int64_t kMaxWindowSteps = int64_t{1} << 30;

int Append(StlFormula* f, StlNode node) {
  f->nodes.push_back(node);
  f->root = static_cast<int>(f->nodes.size()) - 1;
  return f->root;
}

bool IsBinary(StlOp op) {
  return op == StlOp::kAnd || op == StlOp::kOr || op == StlOp::kImplies || op == StlOp::kUntil;
}

bool IsTemporal(StlOp op) {
  return op == StlOp::kAlways || op == StlOp::kEventually || op == StlOp::kUntil;
}

// --- the two semantics ------------------------------------------------------
// Each operator is written once as a template over the sample type; these two
// structs say how a predicate sample is made, what negation does and which of
// two samples min and max pick.

// Robustness: real values; ties go to the earlier worst step.
struct RobustOps {
  using Sample = StlRobustSample;
  static Sample Predicate(double x, int step, int signal) {
    const double v = std::isnan(x) ? -std::numeric_limits<double>::infinity() : x;
    return {v, step, signal};
  }
  static Sample Negate(Sample s) {
    s.value = -s.value;
    return s;
  }
  // True when min over {a, b} picks a.
  static bool MinPicks(const Sample& a, const Sample& b) {
    return a.value < b.value || (a.value == b.value && a.step <= b.step);
  }
  static void MarkOpenEnd(Sample& /*s*/, bool /*is_min*/, int64_t /*nominal_end*/) {}
  static bool MaxPicks(const Sample& a, const Sample& b) {
    return a.value > b.value || (a.value == b.value && a.step <= b.step);
  }
};

// Boolean verdicts with decision steps. Samples are ordered by the key
// (0, decided) for false and (1, -decided) for true: min then picks the
// earliest false (the first violation) or, when all hold, the latest true
// (the verdict needs all of them); max picks the earliest true or, when none
// holds, the latest false.
struct TruthOps {
  using Sample = StlTruthSample;
  static Sample Predicate(double x, int step, int /*signal*/) {
    return {static_cast<uint8_t>(x >= 0.0 ? 1 : 0), step};  // NaN compares false
  }
  static Sample Negate(Sample s) {
    s.holds = s.holds ? 0 : 1;
    return s;
  }
  static bool KeyLessEq(const Sample& a, const Sample& b) {
    if (a.holds != b.holds) return a.holds < b.holds;
    return a.holds ? a.decided >= b.decided : a.decided <= b.decided;
  }
  static bool MinPicks(const Sample& a, const Sample& b) { return KeyLessEq(a, b); }
  // A window cut by the trace end whose verdict still waits for its end (an
  // `always` that has held so far, an `eventually` not yet met) is settled at
  // the window's nominal end.
  static void MarkOpenEnd(Sample& s, bool is_min, int64_t nominal_end) {
    if (is_min == (s.holds != 0)) {
      s.decided = static_cast<int32_t>(std::max<int64_t>(s.decided, nominal_end));
    }
  }
  static bool MaxPicks(const Sample& a, const Sample& b) { return KeyLessEq(b, a); }
};

template <class Ops>
typename Ops::Sample Min2(const typename Ops::Sample& a, const typename Ops::Sample& b) {
  return Ops::MinPicks(a, b) ? a : b;
}

template <class Ops>
typename Ops::Sample Max2(const typename Ops::Sample& a, const typename Ops::Sample& b) {
  return Ops::MaxPicks(a, b) ? a : b;
}

// out[k] = min (kMin) or max over x[j] for j in [k + lo, k + hi], the window
// cut at the last step (a window starting past it sees only the last step).
// out may alias x. One backward pass with a monotone deque kept in `ring`.
template <class Ops, bool kMin>
void WindowedExtremum(std::span<const typename Ops::Sample> x, int lo, int hi,
                      std::span<typename Ops::Sample> out, std::vector<int32_t>* ring) {
  using Sample = typename Ops::Sample;
  const int n = static_cast<int>(x.size());
  assert(lo >= 0 && hi >= lo && "window bounds in steps");
  const auto picks = [](const Sample& a, const Sample& b) {
    return kMin ? Ops::MinPicks(a, b) : Ops::MaxPicks(a, b);
  };
  // width of the window in samples, never more than the trace
  const int width = static_cast<int>(std::min<int64_t>(int64_t{hi} - lo + 1, n));
  const int cap = width + 1;
  if (static_cast<int>(ring->size()) < cap) ring->resize(cap);
  int32_t* buf = ring->data();
  // The deque holds step indices, the newest (smallest) at the front. Each
  // entry is strictly preferred to every entry in front of it, so the back is
  // the extremum of the window [s, s + width - 1].
  int front = 0;  // slot of the newest entry
  int size = 0;
  // i is at most one slot outside [0, cap) in every use below
  const auto slot = [cap](int i) { return i < 0 ? i + cap : (i >= cap ? i - cap : i); };
  // First pass: out[s] = extremum over [s, min(s + width - 1, n - 1)].
  // x[s] is read before out[s] is written, so aliasing is safe.
  for (int s = n - 1; s >= 0; --s) {
    const Sample xs = x[s];
    // drop the entries the new sample beats: they leave the window first
    while (size > 0 && picks(xs, x[buf[front]])) {
      front = slot(front + 1);
      --size;
    }
    front = slot(front - 1);
    buf[front] = s;
    ++size;
    // drop the entries past the window end
    while (buf[slot(front + size - 1)] > s + width - 1) --size;
    out[s] = x[buf[slot(front + size - 1)]];
  }
  // Second pass: shift by lo. out[k] reads out[k + lo] (k + lo >= k), which
  // has not been overwritten yet when k increases.
  if (lo > 0) {
    for (int k = 0; k < n; ++k) out[k] = out[std::min<int64_t>(int64_t{k} + lo, n - 1)];
  }
  // windows reaching past the last step
  for (int64_t k = std::max<int64_t>(0, int64_t{n} - hi); k < n; ++k) {
    if (k + hi > n - 1) Ops::MarkOpenEnd(out[k], kMin, k + hi);
  }
}

// u[k] = unbounded strict until of (phi, psi) at k:
//   max over j >= k of min(psi[j], min over i in [k, j) of phi[i]),
// with the trace held at its last sample. u may alias neither input.
template <class Ops>
void UnboundedUntil(std::span<const typename Ops::Sample> phi,
                    std::span<const typename Ops::Sample> psi, std::span<typename Ops::Sample> u) {
  const int n = static_cast<int>(phi.size());
  // on the held tail the until equals psi at the last step
  u[n - 1] = Max2<Ops>(psi[n - 1], Min2<Ops>(phi[n - 1], psi[n - 1]));
  for (int k = n - 2; k >= 0; --k) u[k] = Max2<Ops>(psi[k], Min2<Ops>(phi[k], u[k + 1]));
}

// Evaluates every node of f over the trace in one lane (robustness or truth).
// nodes: (num_nodes x T); tmp: (2 x T).
template <class Ops>
void EvaluateLane(const StlFormula& f, const StlTrace& trace,
                  std::vector<typename Ops::Sample>* nodes, std::vector<typename Ops::Sample>* tmp,
                  std::vector<int32_t>* ring) {
  using Sample = typename Ops::Sample;
  const int n = trace.length;
  const size_t len = static_cast<size_t>(n);
  nodes->resize(f.nodes.size() * len);
  const auto row = [&](int node) { return std::span<Sample>(nodes->data() + node * len, len); };
  for (int id = 0; id < static_cast<int>(f.nodes.size()); ++id) {
    const StlNode& node = f.nodes[id];
    std::span<Sample> out = row(id);
    switch (node.op) {
      case StlOp::kPredicate: {
        const double* s = trace.values.data() + static_cast<size_t>(node.signal) * len;
        for (int k = 0; k < n; ++k) out[k] = Ops::Predicate(s[k], k, node.signal);
        break;
      }
      case StlOp::kNot: {
        const std::span<const Sample> a = row(node.left);
        for (int k = 0; k < n; ++k) out[k] = Ops::Negate(a[k]);
        break;
      }
      case StlOp::kAnd: {
        const std::span<const Sample> a = row(node.left), b = row(node.right);
        for (int k = 0; k < n; ++k) out[k] = Min2<Ops>(a[k], b[k]);
        break;
      }
      case StlOp::kOr: {
        const std::span<const Sample> a = row(node.left), b = row(node.right);
        for (int k = 0; k < n; ++k) out[k] = Max2<Ops>(a[k], b[k]);
        break;
      }
      case StlOp::kImplies: {
        const std::span<const Sample> a = row(node.left), b = row(node.right);
        for (int k = 0; k < n; ++k) out[k] = Max2<Ops>(Ops::Negate(a[k]), b[k]);
        break;
      }
      case StlOp::kAlways:
      case StlOp::kEventually: {
        const int lo = StlWindowStartSteps(node.lo, trace.dt);
        const int hi = std::max(lo, StlWindowEndSteps(node.hi, trace.dt));
        if (node.op == StlOp::kAlways) {
          WindowedExtremum<Ops, true>(row(node.left), lo, hi, out, ring);
        } else {
          WindowedExtremum<Ops, false>(row(node.left), lo, hi, out, ring);
        }
        break;
      }
      case StlOp::kUntil: {
        // a until[lo, hi] b at k =
        //   min(always[0, lo - 1] a at k, x at min(k + lo, T - 1)),
        //   x = min(eventually[0, hi - lo] b, a until b (unbounded))
        // (Donzé, Ferrère, Maler 2013; exact for robustness as well).
        const int lo = StlWindowStartSteps(node.lo, trace.dt);
        const int hi = std::max(lo, StlWindowEndSteps(node.hi, trace.dt));
        tmp->resize(2 * len);
        std::span<Sample> ev(tmp->data(), len);
        std::span<Sample> un(tmp->data() + len, len);
        const std::span<const Sample> a = row(node.left), b = row(node.right);
        WindowedExtremum<Ops, false>(b, 0, hi - lo, ev, ring);
        UnboundedUntil<Ops>(a, b, un);
        for (int k = 0; k < n; ++k) ev[k] = Min2<Ops>(ev[k], un[k]);
        if (lo > 0) {
          WindowedExtremum<Ops, true>(a, 0, lo - 1, un, ring);  // un now holds always[0, lo-1] a
          for (int k = 0; k < n; ++k) {
            out[k] = Min2<Ops>(un[k], ev[std::min<int64_t>(int64_t{k} + lo, n - 1)]);
          }
        } else {
          std::copy(ev.begin(), ev.end(), out.begin());
        }
        break;
      }
    }
  }
}

std::string Bounds(const StlNode& node) { return fmt::format("[{}, {}]", node.lo, node.hi); }

std::string DumpNode(const StlFormula& f, int id) {
  const StlNode& node = f.nodes[id];
  switch (node.op) {
    case StlOp::kPredicate: return fmt::format("(s{} >= 0)", node.signal);
    case StlOp::kNot: return "not " + DumpNode(f, node.left);
    case StlOp::kAnd:
      return fmt::format("({} and {})", DumpNode(f, node.left), DumpNode(f, node.right));
    case StlOp::kOr:
      return fmt::format("({} or {})", DumpNode(f, node.left), DumpNode(f, node.right));
    case StlOp::kImplies:
      return fmt::format("({} implies {})", DumpNode(f, node.left), DumpNode(f, node.right));
    case StlOp::kAlways: return fmt::format("always{}{}", Bounds(node), DumpNode(f, node.left));
    case StlOp::kEventually:
      return fmt::format("eventually{}{}", Bounds(node), DumpNode(f, node.left));
    case StlOp::kUntil:
      return fmt::format("({} until{} {})", DumpNode(f, node.left), Bounds(node),
                         DumpNode(f, node.right));
  }
  return "?";
}

}  // namespace

int AddPredicate(StlFormula* f, int signal) {
  return Append(f, {.op = StlOp::kPredicate, .signal = signal});
}
int AddNot(StlFormula* f, int operand) { return Append(f, {.op = StlOp::kNot, .left = operand}); }
int AddAnd(StlFormula* f, int left, int right) {
  return Append(f, {.op = StlOp::kAnd, .left = left, .right = right});
}
int AddOr(StlFormula* f, int left, int right) {
  return Append(f, {.op = StlOp::kOr, .left = left, .right = right});
}
int AddImplies(StlFormula* f, int left, int right) {
  return Append(f, {.op = StlOp::kImplies, .left = left, .right = right});
}
int AddAlways(StlFormula* f, double lo, double hi, int operand) {
  return Append(f, {.op = StlOp::kAlways, .left = operand, .lo = lo, .hi = hi});
}
int AddEventually(StlFormula* f, double lo, double hi, int operand) {
  return Append(f, {.op = StlOp::kEventually, .left = operand, .lo = lo, .hi = hi});
}
int AddUntil(StlFormula* f, int left, double lo, double hi, int right) {
  return Append(f, {.op = StlOp::kUntil, .left = left, .right = right, .lo = lo, .hi = hi});
}

int StlWindowStartSteps(double lo, double dt) {
  const double steps = lo / dt;
  const double k = std::ceil(steps - kStepTolerance * std::max(1.0, std::abs(steps)));
  return static_cast<int>(std::clamp<double>(k, 0.0, static_cast<double>(kMaxWindowSteps)));
}

int StlWindowEndSteps(double hi, double dt) {
  const double steps = hi / dt;
  const double k = std::floor(steps + kStepTolerance * std::max(1.0, std::abs(steps)));
  return static_cast<int>(std::clamp<double>(k, 0.0, static_cast<double>(kMaxWindowSteps)));
}

base::Status ValidateStl(const StlFormula& f, int num_signals) {
  const int count = static_cast<int>(f.nodes.size());
  if (count == 0) return base::Status::Error("the formula has no nodes");
  if (f.root < 0 || f.root >= count)
    return base::Status::Error(fmt::format("root {} is not a node", f.root));
  for (int id = 0; id < count; ++id) {
    const StlNode& node = f.nodes[id];
    const auto child_ok = [&](int child) { return child >= 0 && child < id; };
    if (node.op == StlOp::kPredicate) {
      if (node.signal < 0 || node.signal >= num_signals) {
        return base::Status::Error(
            fmt::format("node {}: signal {} outside [0, {})", id, node.signal, num_signals));
      }
      continue;
    }
    if (!child_ok(node.left)) {
      return base::Status::Error(
          fmt::format("node {}: operand {} must be an earlier node", id, node.left));
    }
    if (IsBinary(node.op) && !child_ok(node.right)) {
      return base::Status::Error(
          fmt::format("node {}: operand {} must be an earlier node", id, node.right));
    }
    if (IsTemporal(node.op)) {
      if (!(node.lo >= 0.0) || !(node.hi >= node.lo)) {
        return base::Status::Error(fmt::format(
            "node {}: bounds [{}, {}] must satisfy 0 <= lo <= hi", id, node.lo, node.hi));
      }
    }
  }
  return base::Status::Ok();
}

std::string DumpStl(const StlFormula& f) {
  if (f.root < 0 || f.root >= static_cast<int>(f.nodes.size())) return "<empty>";
  std::string text = DumpNode(f, f.root);
  // the outermost parentheses of a binary root add nothing
  if (text.size() >= 2 && text.front() == '(' && text.back() == ')' &&
      IsBinary(f.nodes[f.root].op)) {
    text = text.substr(1, text.size() - 2);
  }
  return text;
}

int StlSignalCount(const StlFormula& f) {
  int count = 0;
  for (const StlNode& node : f.nodes) {
    if (node.op == StlOp::kPredicate) count = std::max(count, node.signal + 1);
  }
  return count;
}

StlResult MonitorStl(const StlFormula& f, const StlTrace& trace, StlWorkspace* ws) {
  assert(ValidateStl(f, trace.num_signals).ok() && "MonitorStl needs a well-formed formula");
  assert(trace.length >= 1 && trace.dt > 0.0 && "a trace has at least one sample");
  assert(trace.values.size() >= static_cast<size_t>(trace.num_signals) * trace.length &&
         "trace values are (num_signals x length)");
  EvaluateLane<RobustOps>(f, trace, &ws->robust, &ws->tmp_robust, &ws->ring);
  EvaluateLane<TruthOps>(f, trace, &ws->truth, &ws->tmp_truth, &ws->ring);
  const size_t at = static_cast<size_t>(f.root) * trace.length;  // root row, step 0
  const StlRobustSample& r = ws->robust[at];
  const StlTruthSample& b = ws->truth[at];
  StlResult result;
  result.satisfied = b.holds != 0;
  result.robustness = r.value;
  result.worst_step = r.step;
  result.worst_signal = r.signal;
  result.decision_step = b.decided;
  result.worst_time = r.step * trace.dt;
  result.decision_time = b.decided * trace.dt;
  return result;
}

}  // namespace rewardc::runtime
