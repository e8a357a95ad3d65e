#include "tests/compiler/random_program.h"

#include <fmt/format.h>

#include <algorithm>
#include <vector>

namespace rewardc::compiler::testing {
namespace {

// An expression's text and whether it reads an observable. Python evaluates
// expressions of constants only in pure Python floats, which raise on a zero
// divisor or a negative base with a fractional exponent where numpy gives
// inf / NaN; the generator therefore never combines two constant operands.
struct Text {
  std::string s;
  bool varying = false;
};

// A variable in scope: a scalar (dim 0), a vector of dim components, or a
// matrix of rows x dim.
struct Var {
  std::string name;
  int dim = 0;
  int rows = 0;
};

class Generator {
 public:
  Generator(const tasks::TaskSpec& task, uint64_t seed, const RandomProgramOptions& options)
      : rng_(seed), options_(options), torch_(options.torch) {
    if (torch_) options_.allow_early_return = false;
    for (const tasks::Observable& o : task.observables) {
      obs_.push_back({o.name, o.kind == tasks::ObsKind::kScalar ? 0 : o.dim});
    }
  }

  std::string Program() {
    // a random subset of the observables as parameters (at least one)
    for (const Var& o : obs_) {
      if (Chance(0.7)) params_.push_back(o);
    }
    if (params_.empty()) params_.push_back(obs_[Pick(obs_.size())]);
    std::string body;
    const int statements = 1 + static_cast<int>(Pick(options_.statements));
    for (int i = 0; i < statements; ++i) body += Statement(1);
    // the named terms of the total: two to four scalars
    std::vector<std::string> terms;
    const int n_terms = 2 + static_cast<int>(Pick(3));
    for (int i = 0; i < n_terms; ++i) {
      const std::string name = Fresh("term");
      body += Line(1, name + " = " + Bound(Scalar(options_.max_depth)).s);
      terms.push_back(name);
      scalars_.push_back({name, 0});
    }
    dict_return_ = Chance(0.5);
    std::string sum = terms[0];
    for (size_t i = 1; i < terms.size(); ++i) sum += (Chance(0.7) ? " + " : " - ") + terms[i];
    body += Line(1, "total = " + sum);
    if (torch_ && !dict_return_ && Chance(0.4)) {
      // Isaac Gym's `return reward, reset`: the flag is reported and ignored
      body += Line(1, "reset = torch.where(" + Bool(options_.max_depth - 1) +
                          ", torch.ones_like(total), torch.zeros_like(total))");
      body += Line(1, "return total, reset");
    } else {
      body += Line(1, "return " + ReturnValue("total", terms));
    }
    // early returns are added while generating statements; their shape must
    // match the final return's, so they are written after the fact
    std::string text = torch_
                           ? std::string("import torch\n\n\n") +
                                 (Chance(0.5) ? "@torch.jit.script\n" : "") + "def compute_reward("
                           : "import numpy as np\n\n\ndef reward_function(";
    for (size_t i = 0; i < params_.size(); ++i) text += (i ? ", " : "") + params_[i].name;
    text += "):\n";
    // patch early-return placeholders now that the return shape is known
    const std::string marker = "@EARLY@";
    for (size_t at = body.find(marker); at != std::string::npos; at = body.find(marker)) {
      const size_t end = body.find('@', at + marker.size());
      const std::string value = body.substr(at + marker.size(), end - at - marker.size());
      body.replace(at, end + 1 - at, ReturnValue(value, terms, value));
    }
    return text + body;
  }

 private:
  // --- randomness ---
  uint64_t Pick(uint64_t n) { return std::uniform_int_distribution<uint64_t>(0, n - 1)(rng_); }
  bool Chance(double p) { return std::bernoulli_distribution(p)(rng_); }
  template <class T>
  const T& OneOf(const std::vector<T>& v) {
    return v[Pick(v.size())];
  }

  std::string Fresh(const char* stem) { return fmt::format("{}{}", stem, counter_++); }
  // the numpy or the torch spelling
  std::string Fn(const char* np, const char* th) const { return torch_ ? th : np; }
  // component k of a per-env vector: `v[k]`, in batched torch code `v[:, k]`
  std::string Comp(const std::string& v, const std::string& k) const {
    return v + (torch_ ? "[:, " : "[") + k + "]";
  }
  // components lo..hi-1: `v[lo:hi]` / `v[:, lo:hi]`
  std::string Slice(const std::string& v, int lo, int hi) const {
    return fmt::format("{}[{}{}:{}]", v, torch_ ? ":, " : "", lo, hi);
  }
  // the reduction f of a vector: `np.f(v)` / `torch.f(v, dim=-1)`
  std::string Reduce(const char* f, const std::string& v) {
    if (!torch_)
      return (std::string_view(f) == "norm" ? "np.linalg." : "np.") + (f + ("(" + v + ")"));
    if (Chance(0.3)) return fmt::format("({}).{}(dim=-1)", v, f);
    return fmt::format("torch.{}({}, dim={})", f, v, Chance(0.7) ? "-1" : "1");
  }
  // a component of an observable, a per-env value in either style
  Text ObservableComponent() {
    const Var& v = VectorParam();
    return {v.dim == 0 ? v.name : Comp(v.name, std::to_string(Pick(v.dim))), true};
  }
  // A scalar to bind to a name. In torch code a name must hold a tensor (the
  // generator reads every variable as per-env, e.g. in torch.stack), so a
  // constant expression becomes one scaled by an observable component.
  Text Bound(const Text& t) {
    if (!torch_ || t.varying) return t;
    return {"(" + ObservableComponent().s + " * " + t.s + ")", true};
  }
  // A per-env scalar broadcast against a vector: in batched torch a (N,) tensor
  // needs `.unsqueeze(-1)` to meet a (N, d) one; a Python float does not.
  std::string AgainstVector(const Text& t) const {
    return torch_ && t.varying ? "(" + t.s + ").unsqueeze(-1)" : t.s;
  }
  // `[i, j, ...]`: n indices below len, repeats allowed
  std::string IndexList(int n, int len) {
    std::string s = "[";
    for (int k = 0; k < n; ++k) s += (k ? ", " : "") + std::to_string(Pick(len));
    return s + "]";
  }
  static std::string Line(int indent, const std::string& s) {
    return std::string(4 * indent, ' ') + s + "\n";
  }

  // `return total` or `return total, {"term0": term0, ...}`; an early return
  // uses the same keys with `value` for every component
  std::string ReturnValue(const std::string& total, const std::vector<std::string>& terms,
                          const std::string& early = "") {
    if (!dict_return_) return total;
    std::string s = total + ", {";
    for (size_t i = 0; i < terms.size(); ++i) {
      s += fmt::format("{}\"{}\": {}", i ? ", " : "", terms[i], early.empty() ? terms[i] : early);
    }
    return s + "}";
  }

  // --- constants ---
  std::string Constant() {
    static const std::vector<std::string> pool = {"0.5", "2.0",  "1.0",  "3.0",  "0.1",
                                                  "1.5", "0.25", "10.0", "0.8",  "1e-3",
                                                  "4.0", "7.5",  "0.01", "100.0"};
    std::string c = OneOf(pool);
    return Chance(0.15) ? "(-" + c + ")" : c;
  }

  // --- scalar expressions ---
  Text ScalarLeaf() {
    std::vector<int> kinds = {0, 1};
    if (!scalars_.empty()) kinds.push_back(2);
    switch (OneOf(kinds)) {
      case 0: return {Constant(), false};
      case 1: return ObservableComponent();
      default: return {OneOf(scalars_).name, true};
    }
  }

  // A leaf that reads an observable (or a variable that may).
  Text VaryingLeaf() {
    if (!scalars_.empty() && Chance(0.4)) return {OneOf(scalars_).name, true};
    return ObservableComponent();
  }

  const Var& VectorParam() { return OneOf(params_); }

  // binary operands, never both constant
  std::pair<Text, Text> Operands(int depth) {
    Text a = Scalar(depth - 1), b = Scalar(depth - 1);
    if (!a.varying && !b.varying) b = VaryingLeaf();
    return {a, b};
  }

  Text Scalar(int depth) {
    if (depth <= 0 || Chance(0.2)) return ScalarLeaf();
    switch (Pick(16)) {
      case 0:
      case 1:
      case 2: {
        static const std::vector<std::string> ops = {"+", "-", "*", "/", "+", "*", "-"};
        auto [a, b] = Operands(depth);
        return {"(" + a.s + " " + OneOf(ops) + " " + b.s + ")", true};
      }
      case 3: {
        static const std::vector<std::string> ops = {"//", "%"};
        auto [a, b] = Operands(depth);
        return {"(" + a.s + " " + OneOf(ops) + " " + b.s + ")", true};
      }
      case 4: {
        // integer exponents on any base; fractional ones on a non-negative base
        const Text a = Chance(0.5) ? VaryingLeaf() : Scalar(depth - 1);
        if (!a.varying) return {"(" + VaryingLeaf().s + " ** 2)", true};
        static const std::vector<std::string> ints = {"2", "3", "2.0", "(-1)"};
        static const std::vector<std::string> fracs = {"0.5", "1.5", "(-0.5)"};
        if (Chance(0.6)) return {"(" + a.s + " ** " + OneOf(ints) + ")", true};
        return {"(" + Fn("np.abs(", "torch.abs(") + a.s + ") ** " + OneOf(fracs) + ")", true};
      }
      case 5: {
        if (torch_ && Chance(0.3)) {
          // a vec1 and back: `x.unsqueeze(-1)` of a per-env scalar, then its squeeze
          const std::string x = ObservableComponent().s;
          return {Chance(0.5) ? "(" + x + ").unsqueeze(-1).squeeze(-1)"
                              : "torch.squeeze(torch.unsqueeze(" + x + ", -1), -1)",
                  true};
        }
        const Text a = Scalar(depth - 1);
        if (!a.varying) return {"(-" + VaryingLeaf().s + ")", true};
        return {"(-" + a.s + ")", true};
      }
      case 6: {
        static const std::vector<std::string> np_fns = {"np.abs",  "np.exp", "np.sqrt",
                                                        "np.tanh", "abs",    "np.square"};
        static const std::vector<std::string> torch_fns = {
            "torch.abs", "torch.exp", "torch.sqrt", "torch.tanh", "abs", "torch.square"};
        Text a = Scalar(depth - 1);
        if (!a.varying) a = VaryingLeaf();
        return {OneOf(torch_ ? torch_fns : np_fns) + "(" + a.s + ")", true};
      }
      case 7: {
        Text a = Scalar(depth - 1);
        if (!a.varying) a = VaryingLeaf();
        const bool wide = Chance(0.5);
        const std::string lo = wide ? "-1.0" : "0.0", hi = wide ? "2.0" : "1.0";
        if (torch_) return {Clamp(a.s, lo, hi), true};
        return {"np.clip(" + a.s + ", " + lo + ", " + hi + ")", true};
      }
      case 8: {
        static const std::vector<std::string> np_fns = {"np.minimum", "np.maximum", "min", "max"};
        static const std::vector<std::string> torch_fns = {"torch.minimum", "torch.maximum"};
        auto [a, b] = Operands(depth);
        const std::string f = OneOf(torch_ ? torch_fns : np_fns);
        if (f.size() == 3 && Chance(0.3))
          return {f + "(" + a.s + ", " + b.s + ", " + ScalarLeaf().s + ")", true};
        return {f + "(" + a.s + ", " + b.s + ")", true};
      }
      case 9: {
        auto [a, b] = Operands(depth);
        return {Fn("np.where(", "torch.where(") + Bool(depth - 1) + ", " + a.s + ", " + b.s + ")",
                true};
      }
      case 10: {
        if (torch_) {  // batched code has no per-env branches
          if (options_.matrices && Chance(0.5)) return MatrixElement(depth - 1);
          auto [a, b] = Operands(depth);
          return {"torch.where(" + Bool(depth - 1) + ", " + a.s + ", " + b.s + ")", true};
        }
        auto [a, b] = Operands(depth);
        return {"(" + a.s + " if " + Bool(depth - 1) + " else " + b.s + ")", true};
      }
      case 11: {
        if (torch_ || (options_.matrices && Chance(0.3))) return MatrixElement(depth - 1);
        // Python's value semantics: `a and b` is a when a is false, else b
        auto [a, b] = Operands(depth);
        return {"(" + a.s + (Chance(0.5) ? " and " : " or ") + b.s + ")", true};
      }
      case 12:
      case 13: {
        const int d = VectorDim();
        if (d == 0) return VaryingLeaf();
        const std::string v = Vector(d, depth - 1);
        switch (Pick(4)) {
          case 0: return {Reduce("norm", v), true};
          case 1: return {Reduce("sum", v), true};
          case 2: return {Reduce("mean", v), true};
          default:
            if (torch_) return {Reduce("sum", v + " * " + Vector(d, depth - 1)), true};
            return {"np.dot(" + v + ", " + Vector(d, depth - 1) + ")", true};
        }
      }
      case 14: {
        const int d = VectorDim();
        if (d == 0) return VaryingLeaf();
        return {Comp("(" + Vector(d, depth - 1) + ")", std::to_string(Pick(d))), true};
      }
      default: {
        if (VectorDim() != 3 || !HasDim(3)) return ScalarLeaf();
        const std::string a = Vector(3, depth - 1), b = Vector(3, depth - 1);
        return {Comp(torch_ ? "torch.cross(" + a + ", " + b + ", dim=-1)"
                            : "np.cross(" + a + ", " + b + ")",
                     std::to_string(Pick(3))),
                true};
      }
    }
  }

  // --- conditions (truth values; used only where Python wants one) ---
  std::string Bool(int depth) {
    static const std::vector<std::string> cmps = {"<", "<=", ">", ">=", "==", "!="};
    if (depth <= 0 || Chance(0.5)) {
      Text a = Scalar(depth - 1), b = Scalar(depth - 1);
      if (!a.varying && !b.varying) a = VaryingLeaf();
      if (torch_) return "(" + a.s + " " + OneOf(cmps) + " " + b.s + ")";  // no chains on tensors
      if (Chance(0.25)) {
        // a chain: lo < x <= hi
        return "(" + Constant() + " " + OneOf(cmps) + " " + a.s + " " + OneOf(cmps) + " " + b.s +
               ")";
      }
      return "(" + a.s + " " + OneOf(cmps) + " " + b.s + ")";
    }
    if (torch_) {
      switch (Pick(3)) {
        case 0: return "torch.logical_not(" + Bool(depth - 1) + ")";
        case 1: return "torch.logical_and(" + Bool(depth - 1) + ", " + Bool(depth - 1) + ")";
        default: return "torch.logical_or(" + Bool(depth - 1) + ", " + Bool(depth - 1) + ")";
      }
    }
    switch (Pick(3)) {
      case 0: return "(not " + Bool(depth - 1) + ")";
      case 1: return "(" + Bool(depth - 1) + " and " + Bool(depth - 1) + ")";
      default: return "(" + Bool(depth - 1) + " or " + Bool(depth - 1) + ")";
    }
  }

  // --- vector expressions of a given dim ---
  bool HasDim(int d) const {
    for (const Var& v : params_) {
      if (v.dim >= d) return true;
    }
    return false;
  }
  // a vector length some parameter provides (0 if only scalars)
  int VectorDim() {
    std::vector<int> dims;
    for (const Var& v : params_) {
      if (v.dim > 0) dims.push_back(v.dim);
    }
    for (const Var& v : vectors_) dims.push_back(v.dim);
    if (dims.empty()) return 0;
    int d = OneOf(dims);
    if (d > 3 && Chance(0.4)) d = 2;  // slices of wider vectors
    return d;
  }

  std::string VectorLeaf(int d) {
    std::vector<std::string> options;
    for (const Var& v : params_) {
      if (v.dim == d) options.push_back(v.name);
      if (v.dim > d) options.push_back(Slice(v.name, 0, d));
      if (v.dim > d + 1) options.push_back(Slice(v.name, 1, d + 1));
    }
    for (const Var& v : vectors_) {
      if (v.dim == d) options.push_back(v.name);
    }
    if (options.empty() || Chance(0.1)) {
      std::string s = torch_ ? "torch.stack([" : "np.array([";
      for (int k = 0; k < d; ++k) s += (k ? ", " : "") + VaryingLeaf().s;
      return s + (torch_ ? "], dim=-1)" : "])");
    }
    return OneOf(options);
  }

  std::string Vector(int d, int depth) {
    if (depth <= 0 || Chance(0.3)) return VectorLeaf(d);
    switch (Pick(9)) {
      case 0:
      case 1: {
        static const std::vector<std::string> ops = {"+", "-", "*", "/"};
        return "(" + Vector(d, depth - 1) + " " + OneOf(ops) + " " + Vector(d, depth - 1) + ")";
      }
      case 2: {
        static const std::vector<std::string> ops = {"+", "-", "*", "/"};
        const std::string s = AgainstVector(Scalar(depth - 1)), v = Vector(d, depth - 1);
        return Chance(0.5) ? "(" + v + " " + OneOf(ops) + " " + s + ")"
                           : "(" + s + " " + OneOf(ops) + " " + v + ")";
      }
      case 3: {
        if (options_.matrices && Chance(0.4)) return MatrixToVector(d, depth - 1);
        static const std::vector<std::string> np_fns = {"np.abs", "np.tanh", "np.square", "-"};
        static const std::vector<std::string> torch_fns = {"torch.abs", "torch.tanh",
                                                           "torch.square", "-"};
        return OneOf(torch_ ? torch_fns : np_fns) + "(" + Vector(d, depth - 1) + ")";
      }
      case 4:
        if (options_.matrices && Chance(0.3)) return VectorPicks(d, depth - 1);
        if (torch_) return Clamp(Vector(d, depth - 1), "-1.0", "1.0");
        return "np.clip(" + Vector(d, depth - 1) + ", -1.0, 1.0)";
      case 5: {
        if (torch_ && Chance(0.3)) {
          // a per-env scalar as a vec1, broadcast against the vector: `.unsqueeze(-1)` or
          // `[:, None]`, torch's two spellings of the (N, 1) tensor
          // (alternating without a draw: the programs stay those of the seeds before)
          const std::string s = "(" + ObservableComponent().s + ")";
          return s + (variant_++ % 2 == 0 ? ".unsqueeze(-1) * " : "[:, None] * ") +
                 Vector(d, depth - 1);
        }
        static const std::vector<std::string> fns = {"np.minimum", "np.maximum"};
        static const std::vector<std::string> torch_fns = {"torch.minimum", "torch.maximum"};
        return OneOf(torch_ ? torch_fns : fns) + "(" + Vector(d, depth - 1) + ", " +
               Vector(d, depth - 1) + ")";
      }
      case 6:
        // Isaac Gym's quaternion helpers (in the task's quaternion order)
        if (d == 3 && Chance(0.5)) {
          static const std::vector<std::string> fns = {"quat_rotate", "quat_rotate_inverse",
                                                       "quat_apply"};
          return OneOf(fns) + "(" + Vector(4, depth - 1) + ", " + Vector(3, depth - 1) + ")";
        }
        if (d == 4 && Chance(0.5)) {
          return Chance(0.5)
                     ? "quat_mul(" + Vector(4, depth - 1) + ", " + Vector(4, depth - 1) + ")"
                     : "quat_conjugate(" + Vector(4, depth - 1) + ")";
        }
        [[fallthrough]];
      case 7:
        // joined per-env values: scalars side by side, vectors end to end
        if (d <= 4 && Chance(0.5)) {
          std::string s = Fn("np.stack([", "torch.stack([");
          // in torch a stack needs tensors: no bare literal among the scalars
          for (int k = 0; k < d; ++k)
            s += (k ? ", " : "") + (torch_ ? VaryingLeaf().s : Scalar(depth - 1).s);
          if (torch_) return s + (Chance(0.5) ? "], dim=-1)" : "], dim=1)");
          return s + (Chance(0.5) ? "], axis=-1)" : "])");
        }
        if (d >= 2 && Chance(0.6)) {
          const int a = 1 + static_cast<int>(Pick(static_cast<uint64_t>(d - 1)));
          const std::string parts = Vector(a, depth - 1) + ", " + Vector(d - a, depth - 1);
          if (torch_) return "torch.cat([" + parts + (Chance(0.5) ? "], dim=-1)" : "], dim=1)");
          return "np.concatenate([" + parts + (Chance(0.5) ? "])" : "], axis=0)");
        }
        [[fallthrough]];
      default: {
        if (d == 3 && Chance(0.5)) {
          const std::string a = Vector(3, depth - 1), b = Vector(3, depth - 1);
          return torch_ ? "torch.cross(" + a + ", " + b + ", dim=-1)"
                        : "np.cross(" + a + ", " + b + ")";
        }
        if (torch_) {  // the condition as a vec1, as batched torch needs it
          return "torch.where((" + Bool(depth - 1) + ").unsqueeze(-1), " + Vector(d, depth - 1) +
                 ", " + Vector(d, depth - 1) + ")";
        }
        return "np.where(" + Bool(depth - 1) + ", " + Vector(d, depth - 1) + ", " +
               Vector(d, depth - 1) + ")";
      }
    }
  }

  // torch's clamp / clip, with both bounds or one (the other None or left out)
  std::string Clamp(const std::string& x, const std::string& lo, const std::string& hi) {
    const std::string f = Chance(0.5) ? "torch.clamp(" : "torch.clip(";
    switch (Pick(5)) {
      case 0: return f + x + ", " + lo + ", " + hi + ")";
      case 1: return f + x + ", " + lo + ", None)";
      case 2: return f + x + ", None, " + hi + ")";
      case 3: return f + x + ", min=" + lo + ")";
      default: return "(" + x + ").clamp(max=" + hi + ")";
    }
  }

  // --- matrices (options_.matrices) ---

  // A matrix of r rows and c columns: vectors stacked as rows or as columns,
  // elementwise arithmetic, a vector combined with every row, rows picked by
  // an index list.
  std::string Matrix(int r, int c, int depth) {
    std::vector<std::string> named;
    for (const Var& m : matrices_) {
      if (m.rows == r && m.dim == c) named.push_back(m.name);
    }
    if (depth <= 0 || Chance(0.35)) {
      if (!named.empty() && Chance(0.5)) return OneOf(named);
      const bool as_rows = Chance(0.5);
      const int k = as_rows ? r : c, n = as_rows ? c : r;
      std::string s = Fn("np.stack([", "torch.stack([");
      for (int i = 0; i < k; ++i) s += (i ? ", " : "") + Vector(n, depth - 1);
      if (torch_)
        return s + (as_rows ? (Chance(0.5) ? "], dim=1)" : "], dim=-2)")
                            : (Chance(0.5) ? "], dim=-1)" : "], dim=2)"));
      return s + (as_rows ? (Chance(0.5) ? "])" : "], axis=0)")
                          : (Chance(0.5) ? "], axis=-1)" : "], axis=1)"));
    }
    static const std::vector<std::string> ops = {"+", "-", "*"};
    switch (Pick(5)) {
      case 0:
        return "(" + Matrix(r, c, depth - 1) + " " + OneOf(ops) + " " + Matrix(r, c, depth - 1) +
               ")";
      case 1: {
        // torch: a (N,) scalar meets (N, r, c) only as (N, 1, 1); a Python float
        // broadcasts as it is
        // as (N, 1, 1) through `.unsqueeze(-1).unsqueeze(-1)`: every third one scaled by
        // the first parameter's first component (no draw: the programs stay those of the
        // seeds before this form was added)
        std::string ks = torch_ ? Constant() : Scalar(depth - 1).s;
        if (torch_ && variant_++ % 3 == 0 && params_.front().rows == 0) {
          const Var& v = params_.front();
          ks = "(" + (v.dim == 0 ? v.name : Comp(v.name, "0")) + " * " + ks +
               ").unsqueeze(-1).unsqueeze(-1)";
        }
        return "(" + Matrix(r, c, depth - 1) + " " + OneOf(ops) + " " + ks + ")";
      }
      case 2:
        if (torch_) {  // a vector without a batch axis meets every row of every env
          std::string t = "torch.tensor([";
          for (int i = 0; i < c; ++i) t += (i ? ", " : "") + Constant();
          return "(" + Matrix(r, c, depth - 1) + " * " + t + "]))";
        }
        return "(" + Matrix(r, c, depth - 1) + " * " + Vector(c, depth - 1) + ")";
      case 3:
        if (torch_)
          return Chance(0.5) ? "torch.abs(" + Matrix(r, c, depth - 1) + ")"
                             : Clamp(Matrix(r, c, depth - 1), "-1.0", "1.0");
        return Chance(0.5) ? "np.abs(" + Matrix(r, c, depth - 1) + ")"
                           : "np.clip(" + Matrix(r, c, depth - 1) + ", -1.0, 1.0)";
      default: {
        const int from = 2 + static_cast<int>(Pick(3));
        const std::string m = "(" + Matrix(from, c, depth - 1) + ")";
        return torch_ ? m + "[:, " + IndexList(r, from) + ", :]"
                      : m + "[" + IndexList(r, from) + "]";
      }
    }
  }

  int MatrixSide() { return 2 + static_cast<int>(Pick(3)); }

  // A vector of d from a matrix: a row, a column, or a reduction along an axis.
  std::string MatrixToVector(int d, int depth) {
    const int other = MatrixSide();
    const std::string row_of = "(" + Matrix(other, d, depth) + ")";
    switch (Pick(4)) {
      case 0: {  // row i of an (other x d) matrix
        const uint64_t i = Pick(other);
        if (torch_) return fmt::format("{}[:, {}, :]", row_of, i);
        if (Chance(0.5)) return fmt::format("{}[{}]", row_of, i);
        return fmt::format("{}[{}, :]", row_of, i);
      }
      case 1: {  // column j of a (d x other) matrix
        const std::string m = "(" + Matrix(d, other, depth) + ")";
        const uint64_t j = Pick(other);
        if (torch_ && Chance(0.5)) return fmt::format("{}[..., {}]", m, j);
        if (torch_) return fmt::format("{}[:, :, {}]", m, j);
        return fmt::format("{}[:, {}]", m, j);
      }
      case 2: {  // one value per row of a (d x other) matrix
        const std::string m = Matrix(d, other, depth);
        static const std::vector<std::string> np_fns = {"np.sum", "np.mean", "np.max", "np.min",
                                                        "np.linalg.norm"};
        static const std::vector<std::string> torch_fns = {"torch.sum", "torch.mean", "torch.norm"};
        if (torch_) return OneOf(torch_fns) + "(" + m + (Chance(0.5) ? ", dim=-1)" : ", dim=2)");
        return OneOf(np_fns) + "(" + m + (Chance(0.5) ? ", axis=-1)" : ", axis=1)");
      }
      default: {  // one value per column of an (other x d) matrix
        const std::string m = Matrix(other, d, depth);
        static const std::vector<std::string> np_fns = {"np.sum", "np.mean", "np.max", "np.min"};
        static const std::vector<std::string> torch_fns = {"torch.sum", "torch.mean"};
        if (torch_) return OneOf(torch_fns) + "(" + m + (Chance(0.5) ? ", dim=1)" : ", dim=-2)");
        return OneOf(np_fns) + "(" + m + (Chance(0.5) ? ", axis=0)" : ", axis=-2)");
      }
    }
  }

  // One number of a matrix: `m[i, j]` / `m[:, i, j]`.
  Text MatrixElement(int depth) {
    const int r = MatrixSide(), c = MatrixSide();
    return {fmt::format("({})[{}{}, {}]", Matrix(r, c, std::max(depth, 0)), torch_ ? ":, " : "",
                        Pick(r), Pick(c)),
            true};
  }

  // The components of a vector an index list names: `v[[2, 0]]` / `v[:, [2, 0]]`.
  std::string VectorPicks(int d, int depth) {
    int n = VectorDim();
    if (n == 0) n = 3;
    return "(" + Vector(n, depth) + ")" + (torch_ ? "[:, " : "[") + IndexList(d, n) + "]";
  }

  // --- statements ---

  // An update of a scalar variable: `x = x + e`, or `x = e` when plain is
  // allowed. Never `x += e`: a variable may hold a 0-d array (np.where gives
  // one), which numpy updates in place, changing every name bound to it; the
  // reward language has value semantics. Augmented assignment is exercised
  // by the loops, whose accumulators start as Python floats.
  std::string Update(const std::string& name, const std::string& value, bool plain) {
    static const std::vector<std::string> ops = {"+", "-", "*"};
    if (plain && Chance(0.25)) return name + " = " + value;
    return name + " = " + name + " " + OneOf(ops) + " " + value;
  }
  std::string Statement(int indent) {
    const int depth = options_.max_depth;
    if (options_.matrices && Chance(0.12)) {
      const int r = MatrixSide(), c = MatrixSide();
      const std::string name = Fresh("m");
      const std::string line = Line(indent, name + " = " + Matrix(r, c, depth - 1));
      matrices_.push_back({name, c, r});
      return line;
    }
    const uint64_t kind = Pick(9);
    // batched torch code has no per-env branches and does not unpack the batch
    if (torch_ && (kind == 3 || kind == 4 || kind == 5 || kind == 7)) {
      const std::string name = Fresh("s");
      const std::string line = Line(indent, name + " = " + Bound(Scalar(depth)).s);
      scalars_.push_back({name, 0});
      return line;
    }
    switch (kind) {
      case 0:
      case 1: {
        const std::string name = Fresh("s");
        const std::string line = Line(indent, name + " = " + Bound(Scalar(depth)).s);
        scalars_.push_back({name, 0});
        return line;
      }
      case 2: {
        const int d = VectorDim();
        if (d == 0) return Statement(indent);
        const std::string name = Fresh("v");
        const std::string line = Line(indent, name + " = " + Vector(d, depth - 1));
        vectors_.push_back({name, d});
        return line;
      }
      case 3: {
        // tuple unpacking of a vector, or of a tuple of scalars
        const int d = VectorDim();
        std::vector<std::string> names;
        const int k = d >= 2 && d <= 4 ? d : 2;
        for (int i = 0; i < k; ++i) names.push_back(Fresh("u"));
        std::string lhs;
        for (int i = 0; i < k; ++i) lhs += (i ? ", " : "") + names[i];
        std::string rhs;
        if (d == k && Chance(0.6)) {
          rhs = Vector(d, depth - 1);
        } else {
          for (int i = 0; i < k; ++i) rhs += (i ? ", " : "") + Scalar(depth - 1).s;
        }
        for (const std::string& n : names) scalars_.push_back({n, 0});
        return Line(indent, lhs + " = " + rhs);
      }
      case 4: {
        // if / elif / else assigning one variable in every branch
        const std::string name = Fresh("b");
        std::string s = Line(indent, "if " + Bool(depth - 1) + ":");
        s += Line(indent + 1, name + " = " + Scalar(depth - 1).s);
        if (Chance(0.5)) {
          s += Line(indent, "elif " + Bool(depth - 1) + ":");
          s += Line(indent + 1, name + " = " + Scalar(depth - 1).s);
        }
        s += Line(indent, "else:");
        s += Line(indent + 1, name + " = " + Scalar(depth - 1).s);
        scalars_.push_back({name, 0});
        return s;
      }
      case 5: {
        // an if without else updating a variable defined before it
        if (scalars_.empty()) return Statement(indent);
        const std::string name = OneOf(scalars_).name;
        std::string s = Line(indent, "if " + Bool(depth - 1) + ":");
        s += Line(indent + 1, Update(name, Scalar(depth - 1).s, true));
        return s;
      }
      case 6: {
        // an unrolled loop over the components of a vector
        const int d = VectorDim();
        if (d == 0) return Statement(indent);
        const std::string v = VectorLeaf(d);
        const std::string acc = Fresh("acc");
        std::string s = Line(indent, acc + " = " + Constant());
        const int k = 1 + static_cast<int>(Pick(d));
        s += Line(indent, fmt::format("for i in range({}):", k));
        static const std::vector<std::string> ops = {"+=", "-=", "+="};
        std::string x = Comp("(" + v + ")", "i");
        if (Chance(0.5)) x = Fn("np.abs(", "torch.abs(") + x + ")";
        if (Chance(0.25)) {
          // a nested loop whose bounds depend on i (every j stays below k <= d)
          static const std::vector<std::string> bounds = {"i", "i, {}", "{} - i", "i + 1"};
          const std::string bound = fmt::format(fmt::runtime(OneOf(bounds)), k);
          s += Line(indent + 1, "for j in range(" + bound + "):");
          s += Line(indent + 2, acc + " " + OneOf(ops) + " " + Comp("(" + v + ")", "j") + " * " +
                                    x + " * " + Constant());
        } else if (!torch_ && Chance(0.3)) {
          s += Line(indent + 1, "if " + x + " > " + Constant() + ":");
          s += Line(indent + 2, acc + " " + OneOf(ops) + " " + x + " * " + Constant());
        } else {
          s +=
              Line(indent + 1, acc + " " + OneOf(ops) + " " + x + (Chance(0.5) ? " ** 2" : " * i"));
        }
        scalars_.push_back({acc, 0});
        return s;
      }
      case 7: {
        if (!options_.allow_early_return || indent > 1) return Statement(indent);
        // an early return; its value goes into every component of a dict return
        std::string s = Line(indent, "if " + Bool(depth - 1) + ":");
        s += Line(indent + 1, "return @EARLY@" + Scalar(depth - 1).s + "@");
        return s;
      }
      default: {
        if (scalars_.empty()) return Statement(indent);
        return Line(indent, Update(OneOf(scalars_).name, Scalar(depth - 1).s, false));
      }
    }
  }

  std::mt19937_64 rng_;
  RandomProgramOptions options_;
  std::vector<Var> obs_;       // every observable of the task
  std::vector<Var> params_;    // the reward's parameters
  std::vector<Var> scalars_;   // scalar variables defined so far
  std::vector<Var> vectors_;   // vector variables defined so far
  std::vector<Var> matrices_;  // matrix variables defined so far
  bool torch_ = false;
  int counter_ = 0;
  int variant_ = 0;  // picks between spellings of one construct without a draw
  bool dict_return_ = false;
};

}  // namespace

std::string RandomProgram(const tasks::TaskSpec& task, uint64_t seed,
                          const RandomProgramOptions& options) {
  return Generator(task, seed, options).Program();
}

}  // namespace rewardc::compiler::testing
