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

// A variable in scope: a scalar (dim 0) or a vector of dim components.
struct Var {
  std::string name;
  int dim = 0;
};

class Generator {
 public:
  Generator(const tasks::TaskSpec& task, uint64_t seed, const RandomProgramOptions& options)
      : rng_(seed), options_(options) {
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
      body += Line(1, name + " = " + Scalar(options_.max_depth).s);
      terms.push_back(name);
      scalars_.push_back({name, 0});
    }
    dict_return_ = Chance(0.5);
    std::string sum = terms[0];
    for (size_t i = 1; i < terms.size(); ++i) sum += (Chance(0.7) ? " + " : " - ") + terms[i];
    body += Line(1, "total = " + sum);
    body += Line(1, "return " + ReturnValue("total", terms));
    // early returns are added while generating statements; their shape must
    // match the final return's, so they are written after the fact
    std::string text = "import numpy as np\n\n\ndef reward_function(";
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
      case 1: {
        const Var& v = VectorParam();
        if (v.dim == 0) return {v.name, true};
        return {fmt::format("{}[{}]", v.name, Pick(v.dim)), true};
      }
      default: return {OneOf(scalars_).name, true};
    }
  }

  // A leaf that reads an observable (or a variable that may).
  Text VaryingLeaf() {
    if (!scalars_.empty() && Chance(0.4)) return {OneOf(scalars_).name, true};
    const Var& v = VectorParam();
    return {v.dim == 0 ? v.name : fmt::format("{}[{}]", v.name, Pick(v.dim)), true};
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
        return {"(np.abs(" + a.s + ") ** " + OneOf(fracs) + ")", true};
      }
      case 5: {
        const Text a = Scalar(depth - 1);
        if (!a.varying) return {"(-" + VaryingLeaf().s + ")", true};
        return {"(-" + a.s + ")", true};
      }
      case 6: {
        static const std::vector<std::string> fns = {"np.abs",  "np.exp", "np.sqrt",
                                                     "np.tanh", "abs",    "np.square"};
        Text a = Scalar(depth - 1);
        if (!a.varying) a = VaryingLeaf();
        return {OneOf(fns) + "(" + a.s + ")", true};
      }
      case 7: {
        Text a = Scalar(depth - 1);
        if (!a.varying) a = VaryingLeaf();
        const bool wide = Chance(0.5);
        return {
            "np.clip(" + a.s + ", " + (wide ? "-1.0" : "0.0") + ", " + (wide ? "2.0" : "1.0") + ")",
            true};
      }
      case 8: {
        static const std::vector<std::string> fns = {"np.minimum", "np.maximum", "min", "max"};
        auto [a, b] = Operands(depth);
        const std::string f = OneOf(fns);
        if (f.size() == 3 && Chance(0.3))
          return {f + "(" + a.s + ", " + b.s + ", " + ScalarLeaf().s + ")", true};
        return {f + "(" + a.s + ", " + b.s + ")", true};
      }
      case 9: {
        auto [a, b] = Operands(depth);
        return {"np.where(" + Bool(depth - 1) + ", " + a.s + ", " + b.s + ")", true};
      }
      case 10: {
        auto [a, b] = Operands(depth);
        return {"(" + a.s + " if " + Bool(depth - 1) + " else " + b.s + ")", true};
      }
      case 11: {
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
          case 0: return {"np.linalg.norm(" + v + ")", true};
          case 1: return {"np.sum(" + v + ")", true};
          case 2: return {"np.mean(" + v + ")", true};
          default: return {"np.dot(" + v + ", " + Vector(d, depth - 1) + ")", true};
        }
      }
      case 14: {
        const int d = VectorDim();
        if (d == 0) return VaryingLeaf();
        return {"(" + Vector(d, depth - 1) + ")[" + std::to_string(Pick(d)) + "]", true};
      }
      default: {
        if (VectorDim() != 3 || !HasDim(3)) return ScalarLeaf();
        return {"np.cross(" + Vector(3, depth - 1) + ", " + Vector(3, depth - 1) + ")[" +
                    std::to_string(Pick(3)) + "]",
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
      if (Chance(0.25)) {
        // a chain: lo < x <= hi
        return "(" + Constant() + " " + OneOf(cmps) + " " + a.s + " " + OneOf(cmps) + " " + b.s +
               ")";
      }
      return "(" + a.s + " " + OneOf(cmps) + " " + b.s + ")";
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
      if (v.dim > d) options.push_back(fmt::format("{}[0:{}]", v.name, d));
      if (v.dim > d + 1) options.push_back(fmt::format("{}[1:{}]", v.name, d + 1));
    }
    for (const Var& v : vectors_) {
      if (v.dim == d) options.push_back(v.name);
    }
    if (options.empty() || Chance(0.1)) {
      std::string s = "np.array([";
      for (int k = 0; k < d; ++k) s += (k ? ", " : "") + VaryingLeaf().s;
      return s + "])";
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
        const std::string s = Scalar(depth - 1).s, v = Vector(d, depth - 1);
        return Chance(0.5) ? "(" + v + " " + OneOf(ops) + " " + s + ")"
                           : "(" + s + " " + OneOf(ops) + " " + v + ")";
      }
      case 3: {
        static const std::vector<std::string> fns = {"np.abs", "np.tanh", "np.square", "-"};
        return OneOf(fns) + "(" + Vector(d, depth - 1) + ")";
      }
      case 4: return "np.clip(" + Vector(d, depth - 1) + ", -1.0, 1.0)";
      case 5: {
        static const std::vector<std::string> fns = {"np.minimum", "np.maximum"};
        return OneOf(fns) + "(" + Vector(d, depth - 1) + ", " + Vector(d, depth - 1) + ")";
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
          std::string s = "np.stack([";
          for (int k = 0; k < d; ++k) s += (k ? ", " : "") + Scalar(depth - 1).s;
          return s + (Chance(0.5) ? "], axis=-1)" : "])");
        }
        if (d >= 2 && Chance(0.6)) {
          const int a = 1 + static_cast<int>(Pick(static_cast<uint64_t>(d - 1)));
          return "np.concatenate([" + Vector(a, depth - 1) + ", " + Vector(d - a, depth - 1) +
                 (Chance(0.5) ? "])" : "], axis=0)");
        }
        [[fallthrough]];
      default: {
        if (d == 3 && Chance(0.5))
          return "np.cross(" + Vector(3, depth - 1) + ", " + Vector(3, depth - 1) + ")";
        return "np.where(" + Bool(depth - 1) + ", " + Vector(d, depth - 1) + ", " +
               Vector(d, depth - 1) + ")";
      }
    }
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
    switch (Pick(9)) {
      case 0:
      case 1: {
        const std::string name = Fresh("s");
        const std::string line = Line(indent, name + " = " + Scalar(depth).s);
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
        std::string x = "(" + v + ")[i]";
        if (Chance(0.5)) x = "np.abs(" + x + ")";
        if (Chance(0.25)) {
          // a nested loop whose bounds depend on i (every j stays below k <= d)
          static const std::vector<std::string> bounds = {"i", "i, {}", "{} - i", "i + 1"};
          const std::string bound = fmt::format(fmt::runtime(OneOf(bounds)), k);
          s += Line(indent + 1, "for j in range(" + bound + "):");
          s += Line(indent + 2,
                    acc + " " + OneOf(ops) + " (" + v + ")[j] * " + x + " * " + Constant());
        } else if (Chance(0.3)) {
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
  std::vector<Var> obs_;      // every observable of the task
  std::vector<Var> params_;   // the reward's parameters
  std::vector<Var> scalars_;  // scalar variables defined so far
  std::vector<Var> vectors_;  // vector variables defined so far
  int counter_ = 0;
  bool dict_return_ = false;
};

}  // namespace

std::string RandomProgram(const tasks::TaskSpec& task, uint64_t seed,
                          const RandomProgramOptions& options) {
  return Generator(task, seed, options).Program();
}

}  // namespace rewardc::compiler::testing
