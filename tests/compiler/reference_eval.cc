#include "tests/compiler/reference_eval.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <unordered_map>

#include "compiler/builtins.h"
#include "runtime/scalar_ops.h"

namespace rewardc::compiler::testing {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;
constexpr double kE = 2.71828182845904523536;
// Deeper expressions are left alone (the interpreter recurses per node).
constexpr int kMaxExprDepth = 300;

// A construct the evaluator does not model, or one on which Python raises.
struct Stop {
  RefResult::Status status;
  std::string why;
};
[[noreturn]] void Unsupported(const std::string& why) { throw Stop{RefResult::kUnsupported, why}; }
[[noreturn]] void Raises(const std::string& why) { throw Stop{RefResult::kPythonRaises, why}; }

// --- values ---------------------------------------------------------------------

struct Value {
  enum Kind { kNone, kNum, kVec, kTuple, kDict, kStr } kind = kNone;
  double num = 0;
  std::vector<double> vec;        // kVec
  size_t rows = 0;                // kVec: > 0 for a matrix of `rows` rows
  std::vector<Value> items;       // kTuple (tuples and lists); kDict: the values
  std::vector<std::string> keys;  // kDict
  std::string str;                // kStr

  static Value Num(double x) {
    Value v;
    v.kind = kNum;
    v.num = x;
    return v;
  }
  static Value Vec(std::vector<double> xs) {
    Value v;
    v.kind = kVec;
    v.vec = std::move(xs);
    return v;
  }
  // rows x (xs.size() / rows), row-major, as numpy holds one env's 2-d array
  static Value Mat(std::vector<double> xs, size_t rows) {
    Value v = Vec(std::move(xs));
    v.rows = rows;
    return v;
  }
  bool numeric() const { return kind == kNum || kind == kVec; }
  bool is_mat() const { return kind == kVec && rows > 0; }
  size_t cols() const { return rows ? vec.size() / rows : vec.size(); }
  size_t width() const { return kind == kVec ? vec.size() : 1; }
  double at(size_t i) const { return kind == kVec ? vec[i] : num; }
};

const char* KindName(Value::Kind k) {
  switch (k) {
    case Value::kNone: return "None";
    case Value::kNum: return "number";
    case Value::kVec: return "vector or matrix";
    case Value::kTuple: return "tuple";
    case Value::kDict: return "dict";
    case Value::kStr: return "string";
  }
  return "?";
}

void RequireNumeric(const Value& v, const char* what) {
  if (v.kind == Value::kNone) Raises(fmt::format("{}: None is not a number", what));
  if (!v.numeric())
    Unsupported(fmt::format("{}: a {} where a number was expected", what, KindName(v.kind)));
}

double Scalar(const Value& v, const char* what) {
  RequireNumeric(v, what);
  if (v.kind != Value::kNum)
    Unsupported(fmt::format("{}: a vector where a scalar was expected", what));
  return v.num;
}

// f elementwise over one value.
Value Map(const Value& a, const std::function<double(double)>& f, const char* what) {
  RequireNumeric(a, what);
  if (a.kind == Value::kNum) return Value::Num(f(a.num));
  std::vector<double> out(a.vec.size());
  for (size_t i = 0; i < out.size(); ++i) out[i] = f(a.vec[i]);
  return Value::Mat(std::move(out), a.rows);
}

// The shape numeric operands broadcast to, numpy's way on one env's values: a
// scalar or a length-1 vector stretches to anything, a vector combines with
// every row of a matrix as long as a row, matrices only with their own shape.
struct Shape {
  size_t n = 1;     // numbers in the result
  size_t rows = 0;  // > 0: a matrix
};
Shape Broadcast(std::initializer_list<const Value*> values, const char* what) {
  Shape s;
  for (const Value* v : values) {
    if (v->is_mat()) {
      // a 1x1 matrix (`s.unsqueeze(-1).unsqueeze(-1)`) stretches to any other
      if (v->vec.size() == 1 && s.rows) continue;
      if (s.rows == 1 && s.n == 1) s = Shape{};
      if (s.rows && (s.rows != v->rows || s.n != v->vec.size()))
        Unsupported(fmt::format("{}: matrices of different shapes", what));
      s = Shape{v->vec.size(), v->rows};
    }
  }
  for (const Value* v : values) {
    if (v->is_mat() || v->width() == 1) continue;
    const size_t want = s.rows ? s.n / s.rows : std::max(s.n, v->width());
    if (v->width() != want || (!s.rows && s.n != 1 && s.n != want))
      Unsupported(fmt::format("{}: vectors of lengths {} and {}", what, s.n, v->width()));
    if (!s.rows) s.n = want;
  }
  return s;
}
// The number of v that element i of a result of shape s reads.
double BroadcastAt(const Value& v, size_t i, const Shape& s) {
  if (v.width() == 1) return v.at(0);
  if (s.rows && !v.is_mat()) return v.vec[i % (s.n / s.rows)];
  return v.vec[i];
}

// f elementwise over two values, a scalar broadcast against a vector.
Value Zip(const Value& a, const Value& b, const std::function<double(double, double)>& f,
          const char* what) {
  RequireNumeric(a, what);
  RequireNumeric(b, what);
  if (a.kind == Value::kNum && b.kind == Value::kNum) return Value::Num(f(a.num, b.num));
  const Shape s = Broadcast({&a, &b}, what);
  std::vector<double> out(s.n);
  for (size_t i = 0; i < s.n; ++i) out[i] = f(BroadcastAt(a, i, s), BroadcastAt(b, i, s));
  return Value::Mat(std::move(out), s.rows);
}

Value Zip3(const Value& a, const Value& b, const Value& c,
           const std::function<double(double, double, double)>& f, const char* what) {
  RequireNumeric(a, what);
  RequireNumeric(b, what);
  RequireNumeric(c, what);
  if (a.kind == Value::kNum && b.kind == Value::kNum && c.kind == Value::kNum) {
    return Value::Num(f(a.num, b.num, c.num));
  }
  const Shape s = Broadcast({&a, &b, &c}, what);
  std::vector<double> out(s.n);
  for (size_t i = 0; i < s.n; ++i)
    out[i] = f(BroadcastAt(a, i, s), BroadcastAt(b, i, s), BroadcastAt(c, i, s));
  return Value::Mat(std::move(out), s.rows);
}

// The numbers of a vector, a scalar, or a tuple / list of scalars.
std::vector<double> Elements(const Value& v, const char* what) {
  if (v.kind == Value::kNum) return {v.num};
  if (v.kind == Value::kVec) return v.vec;
  if (v.kind == Value::kTuple) {
    std::vector<double> out;
    for (const Value& x : v.items) {
      for (double d : Elements(x, what)) out.push_back(d);
    }
    return out;
  }
  RequireNumeric(v, what);
  return {};
}

// --- numeric rules (numpy float64, Python where the language follows Python) ---

bool Truth(double x) { return x != 0; }  // NaN is true, as in Python and numpy

// numpy's divmod for float64: the quotient rounded toward -inf with the
// remainder taking the divisor's sign; a zero divisor gives a / b and NaN.
void NumpyDivMod(double a, double b, double* quotient, double* remainder) {
  double mod = std::fmod(a, b);
  if (b == 0) {
    *remainder = mod;
    *quotient = a / b;
    return;
  }
  double div = (a - mod) / b;
  if (mod != 0) {
    if (std::signbit(b) != std::signbit(mod) && !std::isnan(mod)) {
      mod += b;
      div -= 1.0;
    }
  } else {
    mod = std::copysign(0.0, b);
  }
  double floordiv;
  if (div != 0) {
    floordiv = std::floor(div);
    if (div - floordiv > 0.5) floordiv += 1.0;
  } else {
    floordiv = std::copysign(0.0, a / b);
  }
  *quotient = floordiv;
  *remainder = mod;
}
double FloorDivide(double a, double b) {
  double q, r;
  NumpyDivMod(a, b, &q, &r);
  return q;
}
double Remainder(double a, double b) {
  double q, r;
  NumpyDivMod(a, b, &q, &r);
  return r;
}

// `**` with the exponent 2 squares, as numpy's array power and torch.pow do
// (a multiply, correctly rounded); pow may round a tie the other way.
double Power(double x, double y) {
  if (y == 2.0) return x * x;
  return std::pow(x, y);
}

// numpy's minimum / maximum propagate NaN; of two equal values (+0 and -0)
// they give the second, as numpy 1.24 does (np.maximum(-0.0, 0.0) is 0.0,
// np.maximum(0.0, -0.0) is -0.0; reductions fold the same way).
double NpMinimum(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return kNan;
  return a < b ? a : b;
}
double NpMaximum(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return kNan;
  return a > b ? a : b;
}
// Python's min / max keep the running value unless the next one is strictly
// smaller / larger.
double PyMin(double current, double next) { return next < current ? next : current; }
double PyMax(double current, double next) { return next > current ? next : current; }

double NpSign(double x) {
  if (std::isnan(x)) return kNan;
  return x > 0 ? 1.0 : x < 0 ? -1.0 : 0.0;
}

// numpy's add.reduce: the identity (+0) plus the pairwise sum of the values
// (eight running sums for blocks of 8 or more, combined as a tree).
double PairwiseBlock(const double* x, size_t n) {
  if (n < 8) {
    double s = x[0];
    for (size_t i = 1; i < n; ++i) s += x[i];
    return s;
  }
  if (n <= 128) {
    double r[8];
    for (int k = 0; k < 8; ++k) r[k] = x[k];
    size_t i = 8;
    for (; i + 8 <= n; i += 8) {
      for (int k = 0; k < 8; ++k) r[k] += x[i + k];
    }
    double s = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    for (; i < n; ++i) s += x[i];
    return s;
  }
  size_t half = n / 2;
  half -= half % 8;
  return PairwiseBlock(x, half) + PairwiseBlock(x + half, n - half);
}
// libm's tanh moved `ulps` doubles down (< 0) or up (> 0), kept within [-1, 1]
// (see ReferenceOptions).
double MovedTanh(double x, int ulps) {
  double y = std::tanh(x);
  const double towards = ulps < 0 ? -kInf : kInf;
  for (int i = 0; i < std::abs(ulps); ++i) y = std::nextafter(y, towards);
  return ulps == 0 ? y : std::clamp(y, -1.0, 1.0);
}

// Whether a reward's text may call tanh (np.tanh, math.tanh, torch.tanh, x.tanh()).
bool UsesTanh(const FrontEnd& fe) { return fe.source->text().find("tanh") != std::string::npos; }

double NumpySum(const std::vector<double>& x) {
  if (x.empty()) return 0.0;
  return 0.0 + PairwiseBlock(x.data(), x.size());
}
double PythonSum(const std::vector<double>& x) {
  double s = 0.0;  // Python's sum() starts from the integer 0
  for (double v : x) s += v;
  return s;
}
double Dot(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> p(a.size());
  for (size_t i = 0; i < a.size(); ++i) p[i] = a[i] * b[i];
  return NumpySum(p);
}

// --- the interpreter -------------------------------------------------------------

struct Frame {
  std::map<std::string, Value> vars;
};

// How a block ended.
enum class Flow { kNext, kReturn };

class Interpreter {
 public:
  Interpreter(const FrontEnd& fe, const tasks::TaskSpec& task,
              const std::vector<std::vector<double>>& obs, const ReferenceOptions& options)
      : fe_(fe),
        task_(task),
        obs_(obs),
        tanh_ulps_(options.tanh_ulps),
        rewardc_tanh_(options.rewardc_tanh) {}

  RefResult Run() {
    RefResult result;
    try {
      const Module& module = fe_.module;
      const Function* entry = fe_.check.entry;
      if (entry == nullptr) Unsupported("no entry function");
      for (const auto& fn : module.functions) functions_[fn->name] = fn.get();
      CheckDepth(module);
      CollectComponentTerms(*entry);
      for (const StmtPtr& s : module.imports) Import(*s);
      // module-level constants, in order
      for (const StmtPtr& s : module.other) {
        if (s->kind == StmtKind::kAssign && s->value) {
          Frame empty;
          const Value v = Eval(*s->value, empty);
          for (const ExprPtr& t : s->targets) Bind(*t, v, module_constants_);
        }
      }
      Frame frame;
      for (const Param& p : entry->params) {
        if (const tasks::Observable* o = task_.FindObservable(p.name)) {
          frame.vars[p.name] = ObservableValue(*o);
        } else if (const tasks::Constant* c = task_.FindConstant(p.name)) {
          frame.vars[p.name] = ConstantParam(*c);
        } else if (task_.IsObservableGroup(p.name)) {  // a dict of the group's observables
          Value d;
          d.kind = Value::kDict;
          for (const tasks::Observable& o : task_.observables) {
            if (o.group != p.name) continue;
            d.keys.push_back(o.name);
            d.items.push_back(ObservableValue(o));
          }
          frame.vars[p.name] = std::move(d);
        } else if (p.default_value) {
          Frame module_scope;  // Python evaluates defaults where the function is defined
          frame.vars[p.name] = Eval(*p.default_value, module_scope);
        } else {
          Unsupported("parameter without a value: " + p.name);
        }
      }
      Value ret;
      if (ExecBlock(entry->body, frame, &ret) != Flow::kReturn)
        Raises("the reward fell off its end");
      Finish(ret, &result);
    } catch (const Stop& stop) {
      result = RefResult{};
      result.status = stop.status;
      result.error = stop.why;
    }
    return result;
  }

 private:
  // --- setup ---

  int Depth(const Expr* e) const {
    if (e == nullptr) return 0;
    int d = 0;
    for (const ExprPtr& a : e->args) d = std::max(d, Depth(a.get()));
    for (const ExprPtr& a : e->kwargs) d = std::max(d, Depth(a.get()));
    return d + 1;
  }
  int BlockDepth(const Block& b) const {
    int d = 0;
    for (const StmtPtr& s : b) {
      d = std::max({d, Depth(s->value.get()), BlockDepth(s->body), BlockDepth(s->orelse)});
      for (const ExprPtr& t : s->targets) d = std::max(d, Depth(t.get()));
    }
    return d;
  }
  void CheckDepth(const Module& module) const {
    int d = BlockDepth(module.other);
    for (const auto& fn : module.functions) {
      d = std::max(d, BlockDepth(fn->body));
      for (const Param& p : fn->params) d = std::max(d, Depth(p.default_value.get()));
    }
    if (d > kMaxExprDepth) Unsupported(fmt::format("expressions nest {} deep", d));
  }

  // The checker's components are (name, span); the span finds the term's
  // node, whose value is recorded whenever it is evaluated.
  void CollectComponentTerms(const Function& entry) {
    const CheckResult& check = fe_.check;
    if (check.returns_components_dict || check.components.size() < 2) return;
    // Lowering reads components from the entry's last top-level return when
    // it has a single return statement (with early returns the terms' values
    // would depend on the path taken).
    int returns = 0;
    std::function<void(const Block&)> count = [&](const Block& b) {
      for (const StmtPtr& s : b) {
        if (s->kind == StmtKind::kReturn) ++returns;
        count(s->body);
        count(s->orelse);
      }
    };
    count(entry.body);
    const bool top_level_return =
        std::any_of(entry.body.begin(), entry.body.end(),
                    [](const StmtPtr& s) { return s->kind == StmtKind::kReturn; });
    if (returns != 1 || !top_level_return) return;
    traced_ = true;
    std::map<std::pair<uint32_t, uint32_t>, std::vector<size_t>> wanted;
    for (size_t i = 0; i < check.components.size(); ++i) {
      wanted[{check.components[i].span.begin, check.components[i].span.end}].push_back(i);
    }
    term_values_.assign(check.components.size(), std::nullopt);
    std::function<void(const Expr*)> visit = [&](const Expr* e) {
      if (e == nullptr) return;
      auto it = wanted.find({e->span.begin, e->span.end});
      // the outermost node with the span is the term (a parenthesised term
      // shares its span with nothing else)
      if (it != wanted.end() && !term_of_.count(e)) {
        term_of_[e] = it->second;
        wanted.erase(it);
      }
      for (const ExprPtr& a : e->args) visit(a.get());
      for (const ExprPtr& a : e->kwargs) visit(a.get());
    };
    std::function<void(const Block&)> walk = [&](const Block& b) {
      for (const StmtPtr& s : b) {
        visit(s->value.get());
        for (const ExprPtr& t : s->targets) visit(t.get());
        walk(s->body);
        walk(s->orelse);
      }
    };
    walk(entry.body);
  }

  Value ObservableValue(const tasks::Observable& o) const {
    for (size_t f = 0; f < task_.observables.size(); ++f) {
      if (task_.observables[f].name != o.name) continue;
      if (f >= obs_.size()) Unsupported("observation missing: " + o.name);
      if (o.kind == tasks::ObsKind::kScalar) return Value::Num(obs_[f].at(0));
      if (o.kind == tasks::ObsKind::kMatrix) return Value::Mat(obs_[f], o.rows);
      return Value::Vec(obs_[f]);
    }
    Unsupported("unknown observable " + o.name);
  }

  void Import(const Stmt& s) {
    if (s.kind != StmtKind::kFromImport) return;  // module aliases: calls carry their builtin
    const std::string root = s.text.substr(0, s.text.find('.'));
    Library lib;
    if (!ModuleFromName(root, &lib)) return;
    const std::string rest =
        s.text.size() > root.size() ? s.text.substr(root.size() + 1) + "." : "";
    for (size_t i = 0; i < s.names.size() && i < s.aliases.size(); ++i) {
      if (const Builtin* b = FindBuiltin(lib, rest + s.names[i])) imported_[s.aliases[i]] = b;
    }
  }

  // --- statements ---

  Flow ExecBlock(const Block& block, Frame& frame, Value* ret) {
    for (const StmtPtr& s : block) {
      if (Exec(*s, frame, ret) == Flow::kReturn) return Flow::kReturn;
    }
    return Flow::kNext;
  }

  void Bind(const Expr& target, const Value& v, std::map<std::string, Value>& vars) {
    if (target.kind == ExprKind::kName) {
      vars[target.text] = v;
      return;
    }
    if (target.kind == ExprKind::kTuple || target.kind == ExprKind::kList) {
      std::vector<Value> parts;
      if (v.kind == Value::kTuple) {
        parts = v.items;
      } else if (v.kind == Value::kVec) {
        if (v.is_mat()) Unsupported("unpacking a matrix");
        for (double x : v.vec) parts.push_back(Value::Num(x));
      } else {
        Raises(fmt::format("cannot unpack a {}", KindName(v.kind)));
      }
      if (parts.size() != target.args.size()) {
        Raises(fmt::format("unpacking {} values into {} names", parts.size(), target.args.size()));
      }
      for (size_t i = 0; i < parts.size(); ++i) Bind(*target.args[i], parts[i], vars);
      return;
    }
    if (target.kind == ExprKind::kSubscript && target.args[0]->kind == ExprKind::kName) {
      // `v[k] = x` / `v[:, k] = x`: component k of a local vector
      auto it = vars.find(target.args[0]->text);
      if (it == vars.end() || it->second.kind != Value::kVec) Raises("component of a non-vector");
      if (it->second.is_mat()) Unsupported("assigning a component of a matrix");
      std::vector<double>& vec = it->second.vec;
      const std::optional<double> index = target.args.back()->type.constant;
      if (!index) Unsupported("component index that is not a constant");
      long k = static_cast<long>(*index);
      if (k < 0) k += static_cast<long>(vec.size());
      if (k < 0 || k >= static_cast<long>(vec.size())) Raises("index out of range");
      vec[static_cast<size_t>(k)] = Scalar(v, "a component");
      return;
    }
    Unsupported("assignment to something other than names");
  }

  Flow Exec(const Stmt& s, Frame& frame, Value* ret) {
    switch (s.kind) {
      case StmtKind::kExpr:
      case StmtKind::kPass: return Flow::kNext;  // a bare expression changes nothing
      case StmtKind::kImport:
      case StmtKind::kFromImport: Import(s); return Flow::kNext;
      case StmtKind::kAssign: {
        const Value v = Eval(*s.value, frame);
        for (const ExprPtr& t : s.targets) Bind(*t, v, frame.vars);
        return Flow::kNext;
      }
      case StmtKind::kAnnAssign:
        if (s.value) Bind(*s.targets.at(0), Eval(*s.value, frame), frame.vars);
        return Flow::kNext;
      case StmtKind::kAugAssign: {
        const Expr& target = *s.targets.at(0);
        if (target.kind != ExprKind::kName) Unsupported("augmented assignment to a non-name");
        const Value lhs = Eval(target, frame);
        const Value rhs = Eval(*s.value, frame);
        frame.vars[target.text] = Binary(s.op, lhs, rhs);
        return Flow::kNext;
      }
      case StmtKind::kIf: {
        const double c = Scalar(Eval(*s.value, frame), "if condition");
        return ExecBlock(Truth(c) ? s.body : s.orelse, frame, ret);
      }
      case StmtKind::kFor: return ExecFor(s, frame, ret);
      case StmtKind::kReturn:
        *ret = s.value ? Eval(*s.value, frame) : Value{};
        return Flow::kReturn;
      default: Unsupported("statement outside the language");
    }
  }

  Flow ExecFor(const Stmt& s, Frame& frame, Value* ret) {
    if (!s.orelse.empty()) Unsupported("for ... else");
    const Expr& iter = *s.value;
    std::vector<Value> items;
    if (iter.kind == ExprKind::kCall && iter.args[0]->kind == ExprKind::kName &&
        iter.args[0]->text == "range" && !frame.vars.count("range")) {
      std::vector<double> b;
      for (size_t i = 1; i < iter.args.size(); ++i)
        b.push_back(Scalar(Eval(*iter.args[i], frame), "range bound"));
      if (b.empty() || b.size() > 3) Unsupported("range arity");
      for (double x : b) {
        if (x != std::floor(x) || std::fabs(x) > 1e6) Raises("range bound is not an integer");
      }
      const double start = b.size() >= 2 ? b[0] : 0, stop = b.size() >= 2 ? b[1] : b[0];
      const double step = b.size() == 3 ? b[2] : 1;
      if (step == 0) Raises("range step is zero");
      for (double v = start; step > 0 ? v < stop : v > stop; v += step) {
        items.push_back(Value::Num(v));
        if (items.size() > 100000) Unsupported("loop too long");
      }
    } else {
      const Value seq = Eval(iter, frame);
      if (seq.is_mat()) Unsupported("loop over a matrix");
      if (seq.kind == Value::kVec) {
        for (double x : seq.vec) items.push_back(Value::Num(x));
      } else if (seq.kind == Value::kTuple) {
        items = seq.items;
      } else {
        Unsupported(fmt::format("loop over a {}", KindName(seq.kind)));
      }
    }
    for (const Value& item : items) {
      Bind(*s.targets.at(0), item, frame.vars);
      if (ExecBlock(s.body, frame, ret) == Flow::kReturn) return Flow::kReturn;
    }
    return Flow::kNext;
  }

  // --- expressions ---

  Value Eval(const Expr& e, Frame& frame) {
    Value v = EvalInner(e, frame);
    if (auto it = term_of_.find(&e); it != term_of_.end()) {
      for (size_t i : it->second) {
        if (v.kind == Value::kNum) term_values_[i] = v.num;
      }
    }
    return v;
  }

  Value Lookup(const Expr& name, Frame& frame) {
    const std::string& n = name.text;
    if (auto it = frame.vars.find(n); it != frame.vars.end()) return it->second;
    if (auto it = module_constants_.find(n); it != module_constants_.end()) return it->second;
    if (auto it = imported_.find(n); it != imported_.end()) return ConstantOf(*it->second);
    if (const tasks::Observable* o = task_.FindObservable(n)) return ObservableValue(*o);
    Raises("unbound name " + n);
  }

  // A task constant as the reward receives it: a number, a vector, a matrix
  // or a dict of named numbers.
  static Value ConstantParam(const tasks::Constant& c) {
    using K = tasks::Constant::Kind;
    switch (c.kind) {
      case K::kNumber:
      case K::kBool: return Value::Num(c.values.at(0));
      case K::kVector: return Value::Vec(c.values);
      case K::kDict: {
        Value d;
        d.kind = Value::kDict;
        d.keys = c.keys;
        for (double v : c.values) d.items.push_back(Value::Num(v));
        return d;
      }
      case K::kMatrix: return Value::Mat(c.values, static_cast<size_t>(c.rows));
    }
    Unsupported("a constant of an unknown kind");
  }

  static Value ConstantOf(const Builtin& b) {
    switch (b.op) {
      case BuiltinOp::kPi: return Value::Num(kPi);
      case BuiltinOp::kE: return Value::Num(kE);
      case BuiltinOp::kInf: return Value::Num(kInf);
      case BuiltinOp::kNan: return Value::Num(kNan);
      default: Unsupported(fmt::format("builtin `{}` used as a value", b.name));
    }
  }

  Value EvalInner(const Expr& e, Frame& frame) {
    switch (e.kind) {
      case ExprKind::kNumber:
      case ExprKind::kBool: return Value::Num(e.number);
      case ExprKind::kNone: return Value{};
      case ExprKind::kString: {
        Value v;
        v.kind = Value::kStr;
        v.str = e.text;
        return v;
      }
      case ExprKind::kName: return Lookup(e, frame);
      case ExprKind::kAttribute: return Attribute(e, frame);
      case ExprKind::kUnary: {
        const Value a = Eval(*e.args[0], frame);
        switch (e.op) {
          case Op::kPos:
            return Map(
                a, [](double x) { return x; }, "unary +");
          case Op::kNeg:
            return Map(
                a, [](double x) { return -x; }, "unary -");
          case Op::kInvert:
            return Map(
                a, [](double x) { return Truth(x) ? 0.0 : 1.0; }, "~");
          default: Unsupported("unary operator");
        }
      }
      case ExprKind::kBinary: return Binary(e.op, Eval(*e.args[0], frame), Eval(*e.args[1], frame));
      case ExprKind::kCompare: {
        std::vector<Value> vals;
        for (const ExprPtr& a : e.args) vals.push_back(Eval(*a, frame));
        Value acc;
        for (size_t i = 0; i < e.ops.size(); ++i) {
          const Op op = e.ops[i];
          const Value pair = Zip(
              vals[i], vals[i + 1],
              [op](double x, double y) {
                switch (op) {
                  case Op::kLt: return x < y ? 1.0 : 0.0;
                  case Op::kLe: return x <= y ? 1.0 : 0.0;
                  case Op::kGt: return x > y ? 1.0 : 0.0;
                  case Op::kGe: return x >= y ? 1.0 : 0.0;
                  case Op::kEq: return x == y ? 1.0 : 0.0;
                  case Op::kNe: return x != y ? 1.0 : 0.0;
                  default: Unsupported("comparison operator");
                }
              },
              "comparison");
          acc = i == 0 ? pair
                       : Zip(
                             acc, pair,
                             [](double x, double y) { return Truth(x) && Truth(y) ? 1.0 : 0.0; },
                             "comparison chain");
        }
        return acc;
      }
      case ExprKind::kAnd:
      case ExprKind::kOr: {
        // Python: the first operand that decides, as it is
        Value v = Eval(*e.args[0], frame);
        for (size_t i = 1; i < e.args.size(); ++i) {
          const bool t = Truth(Scalar(v, e.kind == ExprKind::kAnd ? "and" : "or"));
          if (e.kind == ExprKind::kAnd ? !t : t) return v;
          v = Eval(*e.args[i], frame);
        }
        Scalar(v, "and/or operand");
        return v;
      }
      case ExprKind::kNot:
        return Value::Num(Truth(Scalar(Eval(*e.args[0], frame), "not")) ? 0.0 : 1.0);
      case ExprKind::kIfExp: {
        const double c = Scalar(Eval(*e.args[0], frame), "conditional expression");
        return Eval(*e.args[Truth(c) ? 1 : 2], frame);
      }
      case ExprKind::kTuple:
      case ExprKind::kList: {
        Value t;
        t.kind = Value::kTuple;
        for (const ExprPtr& a : e.args) t.items.push_back(Eval(*a, frame));
        return t;
      }
      case ExprKind::kDict: {
        Value d;
        d.kind = Value::kDict;
        for (size_t i = 0; i + 1 < e.args.size(); i += 2) {
          const Value k = Eval(*e.args[i], frame);
          if (k.kind != Value::kStr) Unsupported("dict key that is not a string");
          d.keys.push_back(k.str);
          d.items.push_back(Eval(*e.args[i + 1], frame));
        }
        return d;
      }
      case ExprKind::kSubscript: return Subscript(e, frame);
      case ExprKind::kCall: return Call(e, frame);
      default: Unsupported("expression outside the language");
    }
  }

  Value Binary(Op op, const Value& a, const Value& b) {
    switch (op) {
      case Op::kAdd:
        return Zip(
            a, b, [](double x, double y) { return x + y; }, "+");
      case Op::kSub:
        return Zip(
            a, b, [](double x, double y) { return x - y; }, "-");
      case Op::kMul:
        return Zip(
            a, b, [](double x, double y) { return x * y; }, "*");
      case Op::kDiv:
        return Zip(
            a, b, [](double x, double y) { return x / y; }, "/");
      case Op::kFloorDiv: return Zip(a, b, FloorDivide, "//");
      case Op::kMod: return Zip(a, b, Remainder, "%");
      case Op::kPow: return Zip(a, b, Power, "**");
      case Op::kBitAnd:
        return Zip(
            a, b, [](double x, double y) { return Truth(x) && Truth(y) ? 1.0 : 0.0; }, "&");
      case Op::kBitOr:
        return Zip(
            a, b, [](double x, double y) { return Truth(x) || Truth(y) ? 1.0 : 0.0; }, "|");
      case Op::kBitXor:
        return Zip(
            a, b, [](double x, double y) { return Truth(x) != Truth(y) ? 1.0 : 0.0; }, "^");
      case Op::kMatMul: {
        if (a.kind != Value::kVec || b.kind != Value::kVec || a.width() != b.width() ||
            a.is_mat() || b.is_mat())
          Unsupported("@ of non-vectors");
        return Value::Num(Dot(a.vec, b.vec));
      }
      default: Unsupported(fmt::format("binary operator {}", OpText(op)));
    }
  }

  // np.pi, math.e, x.T, x.real (methods are handled in Call).
  Value Attribute(const Expr& e, Frame& frame) {
    const Expr& base = *e.args[0];
    if (base.type.kind == TypeKind::kModule) {
      const std::string& path = base.type.name;  // "numpy", "numpy.linalg"
      const std::string root = path.substr(0, path.find('.'));
      Library lib;
      if (!ModuleFromName(root, &lib)) Unsupported("attribute of module " + path);
      const std::string prefix =
          path.size() > root.size() ? path.substr(root.size() + 1) + "." : "";
      const Builtin* b = FindBuiltin(lib, prefix + e.text);
      if (b == nullptr) Unsupported("unknown attribute " + path + "." + e.text);
      return ConstantOf(*b);
    }
    const Value v = Eval(base, frame);
    if (e.text == "T" || e.text == "real") return v;
    Unsupported("attribute ." + e.text);
  }

  // Python's slice.indices for a sequence of n.
  static std::vector<long> SliceIndices(std::optional<long> lo, std::optional<long> hi,
                                        std::optional<long> st, long n) {
    const long step = st.value_or(1);
    if (step == 0) Raises("slice step is zero");
    const long lower = step > 0 ? 0 : -1, upper = step > 0 ? n : n - 1;
    auto norm = [&](std::optional<long> v, long dflt) {
      if (!v) return dflt;
      long x = *v;
      if (x < 0) {
        x += n;
        if (x < lower) x = lower;
      } else if (x > upper) {
        x = upper;
      }
      return x;
    };
    const long start = norm(lo, step > 0 ? lower : upper);
    const long stop = norm(hi, step > 0 ? upper : lower);
    std::vector<long> out;
    for (long k = start; step > 0 ? k < stop : k > stop; k += step) out.push_back(k);
    return out;
  }

  long IndexValue(const Expr& x, Frame& frame) {
    const double v = Scalar(Eval(x, frame), "index");
    if (v != std::floor(v) || std::fabs(v) > 1e9) Raises("index is not an integer");
    return static_cast<long>(v);
  }

  static bool Whole(const Expr* x) {
    return x->kind == ExprKind::kEllipsis ||
           (x->kind == ExprKind::kSlice && !x->args[0] && !x->args[1] && !x->args[2]);
  }

  // The positions of an axis of length n that one index names: all of them
  // (no index, `:`, `...`), a slice's, an index list's (a literal list or a
  // vector of whole numbers), or one; *keep says whether the axis stays.
  std::vector<long> PickAxis(const Expr* index, long n, Frame& frame, bool* keep) {
    *keep = true;
    std::vector<long> out;
    if (index == nullptr || Whole(index)) {
      for (long k = 0; k < n; ++k) out.push_back(k);
      return out;
    }
    if (index->kind == ExprKind::kSlice) {
      std::optional<long> b[3];
      for (int i = 0; i < 3; ++i) {
        if (!index->args[i] || index->args[i]->kind == ExprKind::kNone) continue;
        // Python clamps slice bounds to the sequence, however large
        const double v = Scalar(Eval(*index->args[i], frame), "slice bound");
        if (v != std::floor(v)) Raises("slice bound is not an integer");
        b[i] = static_cast<long>(std::clamp(v, -1e15, 1e15));
      }
      out = SliceIndices(b[0], b[1], b[2], n);
      if (out.empty()) Unsupported("empty slice");
      return out;
    }
    const Value v = Eval(*index, frame);
    std::vector<double> picks;
    if (v.kind == Value::kNum) {
      picks = {v.num};
      *keep = false;
    } else if ((v.kind == Value::kVec && !v.is_mat()) || v.kind == Value::kTuple) {
      picks = Elements(v, "index list");
    } else {
      Unsupported(fmt::format("an index that is a {}", KindName(v.kind)));
    }
    for (double d : picks) {
      if (d != std::floor(d) || std::fabs(d) > 1e9) Raises("index is not an integer");
      long k = static_cast<long>(d);
      if (k < 0) k += n;
      if (k < 0 || k >= n) Raises("index out of range");
      out.push_back(k);
    }
    return out;
  }

  // One env's matrix indexed as numpy indexes its (rows, cols) array; in torch
  // code an observable is the batched (num_envs, rows, cols) tensor, whose
  // first index is the batch.
  Value MatrixSubscript(const Value& m, const Expr& e, std::vector<const Expr*> idx, Frame& frame) {
    const bool batched = fe_.check.torch_style && e.args[0]->type.from_observable;
    if (idx.size() == 3) {
      if (!Whole(idx[0])) Unsupported("an index of the batch");
      idx.erase(idx.begin());
    } else if (idx.size() == 2 && idx[0]->kind == ExprKind::kEllipsis) {
      idx[0] = nullptr;
    } else if (idx.size() == 2 && batched && Whole(idx[0])) {
      idx.erase(idx.begin());
    } else if (batched) {
      Unsupported("an index of the batch");
    }
    if (idx.size() > 2) Unsupported("too many indices of a matrix");
    bool keep_rows = true, keep_cols = true;
    const std::vector<long> rows = PickAxis(idx[0], static_cast<long>(m.rows), frame, &keep_rows);
    const std::vector<long> cols =
        PickAxis(idx.size() > 1 ? idx[1] : nullptr, static_cast<long>(m.cols()), frame, &keep_cols);
    std::vector<double> out;
    for (long r : rows) {
      for (long c : cols) out.push_back(m.vec[r * m.cols() + c]);
    }
    if (!keep_rows && !keep_cols) return Value::Num(out.at(0));
    return Value::Mat(std::move(out), keep_rows && keep_cols ? rows.size() : 0);
  }

  Value Subscript(const Expr& e, Frame& frame) {
    const Value base = Eval(*e.args[0], frame);
    std::vector<const Expr*> idx;
    for (size_t i = 1; i < e.args.size(); ++i) idx.push_back(e.args[i].get());
    if (base.is_mat()) return MatrixSubscript(base, e, idx, frame);
    // batched (torch-style) forms: a leading `:` or `...` is the batch of envs
    auto whole = [](const Expr* x) { return Whole(x); };
    while (idx.size() > 1 && whole(idx[0])) idx.erase(idx.begin());
    if (idx.size() != 1) Unsupported("several indices");
    const Expr& index = *idx[0];
    if (base.kind == Value::kDict) {  // a group or dict constant, by its string key
      if (index.kind != ExprKind::kString) Unsupported("a dict index that is not a string");
      for (size_t i = 0; i < base.keys.size(); ++i) {
        if (base.keys[i] == index.text) return base.items[i];
      }
      Raises("KeyError: " + index.text);
    }
    if (base.kind == Value::kTuple) {
      long k = IndexValue(index, frame);
      const long n = static_cast<long>(base.items.size());
      if (k < 0) k += n;
      if (k < 0 || k >= n) Raises("tuple index out of range");
      return base.items[k];
    }
    if (base.kind == Value::kNum) {
      if (whole(&index) || (index.kind == ExprKind::kSlice && !index.args[0] && !index.args[1]))
        return base;
      // `s[:, None]` of a batched scalar: its (num_envs, 1) tensor, a vec1
      if (index.kind == ExprKind::kNone && e.args.size() > 2) return Value::Vec({base.num});
      Unsupported("indexing a scalar");
    }
    if (base.kind != Value::kVec) Unsupported(fmt::format("indexing a {}", KindName(base.kind)));
    if (index.kind == ExprKind::kEllipsis) return base;
    // a slice, an index list (`v[[0, 2]]`, `v[feet_indices]`) or one component
    bool keep = true;
    const std::vector<long> picks =
        PickAxis(&index, static_cast<long>(base.vec.size()), frame, &keep);
    std::vector<double> out;
    for (long k : picks) out.push_back(base.vec[k]);
    return keep ? Value::Vec(std::move(out)) : Value::Num(out.at(0));
  }

  // --- calls ---

  Value Call(const Expr& call, Frame& frame) {
    const Expr& callee = *call.args[0];
    if (callee.type.kind == TypeKind::kFunction) {
      const Function* fn = callee.type.function;
      if (fn == nullptr) Unsupported("call of an unknown function");
      return CallUser(*fn, call, frame);
    }
    if (callee.type.kind != TypeKind::kBuiltin || callee.type.builtin == nullptr) {
      Unsupported("call of something that is not a builtin");
    }
    const Builtin& b = *callee.type.builtin;
    std::vector<Value> args;
    std::vector<const Expr*> arg_exprs;
    if (b.library == Library::kMethod) {
      if (callee.kind != ExprKind::kAttribute) Unsupported("method without a receiver");
      args.push_back(Eval(*callee.args[0], frame));
      arg_exprs.push_back(callee.args[0].get());
    }
    for (size_t i = 1; i < call.args.size(); ++i) {
      args.push_back(Eval(*call.args[i], frame));
      arg_exprs.push_back(call.args[i].get());
    }
    std::map<std::string, Value> kw;
    for (size_t k = 0; k < call.keywords.size() && k < call.kwargs.size(); ++k) {
      kw[call.keywords[k]] = Eval(*call.kwargs[k], frame);
    }
    return CallBuiltin(b, call, args, arg_exprs, kw);
  }

  Value CallUser(const Function& fn, const Expr& call, Frame& caller) {
    if (++call_depth_ > 64) Unsupported("calls nest too deep");
    Frame frame;
    std::vector<bool> have(fn.params.size(), false);
    if (call.args.size() - 1 > fn.params.size()) Raises("too many arguments");
    for (size_t i = 1; i < call.args.size(); ++i) {
      frame.vars[fn.params[i - 1].name] = Eval(*call.args[i], caller);
      have[i - 1] = true;
    }
    for (size_t k = 0; k < call.keywords.size(); ++k) {
      size_t i = 0;
      while (i < fn.params.size() && fn.params[i].name != call.keywords[k]) ++i;
      if (i == fn.params.size() || have[i]) Raises("bad keyword argument " + call.keywords[k]);
      frame.vars[fn.params[i].name] = Eval(*call.kwargs[k], caller);
      have[i] = true;
    }
    for (size_t i = 0; i < fn.params.size(); ++i) {
      if (have[i]) continue;
      if (!fn.params[i].default_value) Raises("missing argument " + fn.params[i].name);
      Frame module_scope;
      frame.vars[fn.params[i].name] = Eval(*fn.params[i].default_value, module_scope);
    }
    Value ret;  // None when the helper falls off its end
    ExecBlock(fn.body, frame, &ret);
    --call_depth_;
    return ret;
  }

  // The constant an argument holds (an axis, a norm order): its value.
  static std::optional<double> ConstantArg(const Value& v) {
    if (v.kind == Value::kNum) return v.num;
    return std::nullopt;
  }

  // A reduction of a matrix along one axis, as numpy reduces one env's
  // (rows, cols) array and torch the batched (num_envs, rows, cols) tensor:
  // the same reduction of each row (the last axis) or of each column. nullopt
  // when no axis is given (a reduction of every number).
  std::optional<Value> ReduceAlongAxis(const Builtin& b, const Expr& call, std::vector<Value> args,
                                       std::vector<const Expr*> arg_exprs,
                                       std::map<std::string, Value> kw) {
    const Value m = args[0];
    std::optional<double> axis;
    for (const char* k : {"dim", "axis"}) {
      if (auto it = kw.find(k); it != kw.end()) {
        axis = Scalar(it->second, "axis");
        kw.erase(it);
      }
    }
    // norm(x, ord, axis) and x.norm(p, dim); the others f(x, axis) and x.f(axis)
    const size_t pos = b.op == BuiltinOp::kNorm ? 2 : 1;
    if (!axis && args.size() > pos && arg_exprs[pos]->type.kind == TypeKind::kInt &&
        args[pos].kind == Value::kNum) {
      axis = args[pos].num;
      args.erase(args.begin() + static_cast<long>(pos));
      arg_exprs.erase(arg_exprs.begin() + static_cast<long>(pos));
    }
    if (!axis) return std::nullopt;
    const bool batched =
        b.library == Library::kTorch || (b.library == Library::kMethod && fe_.check.torch_style);
    const int rank = batched ? 3 : 2;
    const double a = *axis < 0 ? *axis + rank : *axis;
    if (a != rank - 1 && a != rank - 2) Unsupported("a reduction along the batch");
    const bool per_row = a == rank - 1;
    const size_t groups = per_row ? m.rows : m.cols(), len = per_row ? m.cols() : m.rows;
    std::vector<double> values, indices;
    bool tuple = false;
    for (size_t g = 0; g < groups; ++g) {
      std::vector<double> xs(len);
      for (size_t i = 0; i < len; ++i)
        xs[i] = per_row ? m.vec[g * m.cols() + i] : m.vec[i * m.cols() + g];
      args[0] = Value::Vec(std::move(xs));
      const Value r = CallBuiltin(b, call, args, arg_exprs, kw);
      if (r.kind == Value::kTuple && r.items.size() == 2) {  // torch.max(x, dim): (values, indices)
        tuple = true;
        values.push_back(Scalar(r.items[0], b.name));
        indices.push_back(Scalar(r.items[1], b.name));
      } else {
        values.push_back(Scalar(r, b.name));
      }
    }
    if (!tuple) return Value::Vec(std::move(values));
    Value t;
    t.kind = Value::kTuple;
    t.items = {Value::Vec(std::move(values)), Value::Vec(std::move(indices))};
    return t;
  }

  Value CallBuiltin(const Builtin& b, const Expr& call, const std::vector<Value>& args,
                    const std::vector<const Expr*>& arg_exprs,
                    const std::map<std::string, Value>& kw) {
    if (b.rule == ShapeRule::kReduce && !args.empty() && args[0].is_mat()) {
      if (auto r = ReduceAlongAxis(b, call, args, arg_exprs, kw)) return *r;
    } else if (b.rule != ShapeRule::kElementwise1 && b.rule != ShapeRule::kElementwise2 &&
               b.rule != ShapeRule::kElementwise3 && b.rule != ShapeRule::kLike &&
               b.rule != ShapeRule::kStack && b.op != BuiltinOp::kFloat) {
      for (const Value& v : args) {  // the rest read a vector's numbers as one flat row
        if (v.is_mat()) Unsupported(fmt::format("`{}` of a matrix", b.name));
      }
    }
    auto arg = [&](size_t i) -> const Value& {
      if (i >= args.size()) Unsupported(fmt::format("`{}` is missing argument {}", b.name, i));
      return args[i];
    };
    auto un = [&](double (*f)(double)) { return Map(arg(0), f, b.name); };
    auto un_fn = [&](const std::function<double(double)>& f) { return Map(arg(0), f, b.name); };
    auto bin = [&](const std::function<double(double, double)>& f) {
      return Zip(arg(0), arg(1), f, b.name);
    };
    switch (b.op) {
      case BuiltinOp::kAbs: return un([](double x) { return std::fabs(x); });
      case BuiltinOp::kExp: return un([](double x) { return std::exp(x); });
      case BuiltinOp::kLog: return un([](double x) { return std::log(x); });
      case BuiltinOp::kLog2: return un([](double x) { return std::log2(x); });
      case BuiltinOp::kLog10: return un([](double x) { return std::log10(x); });
      case BuiltinOp::kLog1p: return un([](double x) { return std::log1p(x); });
      case BuiltinOp::kExpm1: return un([](double x) { return std::expm1(x); });
      case BuiltinOp::kSqrt: return un([](double x) { return std::sqrt(x); });
      case BuiltinOp::kSquare: return un([](double x) { return x * x; });
      case BuiltinOp::kTanh: {
        if (rewardc_tanh_) return un_fn([](double x) { return runtime::ops::Tanh(x); });
        const int ulps = tanh_ulps_;
        return un_fn([ulps](double x) { return MovedTanh(x, ulps); });
      }
      case BuiltinOp::kSinh: return un([](double x) { return std::sinh(x); });
      case BuiltinOp::kCosh: return un([](double x) { return std::cosh(x); });
      case BuiltinOp::kSin: return un([](double x) { return std::sin(x); });
      case BuiltinOp::kCos: return un([](double x) { return std::cos(x); });
      case BuiltinOp::kTan: return un([](double x) { return std::tan(x); });
      case BuiltinOp::kArcsin: return un([](double x) { return std::asin(x); });
      case BuiltinOp::kArccos: return un([](double x) { return std::acos(x); });
      case BuiltinOp::kArctan: return un([](double x) { return std::atan(x); });
      case BuiltinOp::kSign: return un(NpSign);
      case BuiltinOp::kFloor: return un([](double x) { return std::floor(x); });
      case BuiltinOp::kCeil: return un([](double x) { return std::ceil(x); });
      case BuiltinOp::kRound: return un([](double x) { return std::rint(x); });  // half to even
      case BuiltinOp::kSigmoid: return un([](double x) { return 1.0 / (1.0 + std::exp(-x)); });
      case BuiltinOp::kRelu:
        return un([](double x) { return std::isnan(x) ? x : (x > 0 ? x : 0.0); });
      case BuiltinOp::kNegative: return un([](double x) { return -x; });
      case BuiltinOp::kReciprocal: return un([](double x) { return 1.0 / x; });
      case BuiltinOp::kDeg2Rad: return un_fn([](double x) { return x * (kPi / 180.0); });
      case BuiltinOp::kRad2Deg: return un_fn([](double x) { return x * (180.0 / kPi); });
      case BuiltinOp::kIsNan: return un([](double x) { return std::isnan(x) ? 1.0 : 0.0; });
      case BuiltinOp::kIsInf: return un([](double x) { return std::isinf(x) ? 1.0 : 0.0; });
      case BuiltinOp::kIsFinite: return un([](double x) { return std::isfinite(x) ? 1.0 : 0.0; });
      case BuiltinOp::kLogicalNot: return un([](double x) { return Truth(x) ? 0.0 : 1.0; });
      case BuiltinOp::kBool: return un([](double x) { return Truth(x) ? 1.0 : 0.0; });
      case BuiltinOp::kFloat: {
        const Value& x = arg(0);
        if (x.kind == Value::kStr) {
          std::string s = x.str;
          std::transform(s.begin(), s.end(), s.begin(),
                         [](unsigned char c) { return std::tolower(c); });
          s.erase(0, s.find_first_not_of(" \t"));
          s.erase(s.find_last_not_of(" \t") + 1);
          if (s == "inf" || s == "+inf" || s == "infinity" || s == "+infinity")
            return Value::Num(kInf);
          if (s == "-inf" || s == "-infinity") return Value::Num(-kInf);
          if (s == "nan" || s == "+nan" || s == "-nan") return Value::Num(kNan);
          Unsupported("float() of the string " + x.str);
        }
        RequireNumeric(x, b.name);
        return x;
      }
      case BuiltinOp::kArctan2: return bin([](double y, double x) { return std::atan2(y, x); });
      case BuiltinOp::kMinimum: return bin(NpMinimum);
      case BuiltinOp::kMaximum: return bin(NpMaximum);
      case BuiltinOp::kPow: return bin(Power);
      case BuiltinOp::kHypot: return bin([](double x, double y) { return std::hypot(x, y); });
      case BuiltinOp::kCopysign: return bin([](double x, double y) { return std::copysign(x, y); });
      case BuiltinOp::kFmod: return bin([](double x, double y) { return std::fmod(x, y); });
      case BuiltinOp::kLogicalAnd:
        return bin([](double x, double y) { return Truth(x) && Truth(y) ? 1.0 : 0.0; });
      case BuiltinOp::kLogicalOr:
        return bin([](double x, double y) { return Truth(x) || Truth(y) ? 1.0 : 0.0; });
      case BuiltinOp::kLogicalXor:
        return bin([](double x, double y) { return Truth(x) != Truth(y) ? 1.0 : 0.0; });
      case BuiltinOp::kFullLike: {
        const Value& shape = arg(0);
        RequireNumeric(shape, b.name);
        const Value& fill = arg(1);
        if (shape.kind == Value::kNum) return Value::Num(Scalar(fill, b.name));
        return Zip(
            shape, fill, [](double, double v) { return v; }, b.name);
      }
      case BuiltinOp::kWhere:
        return Zip3(
            arg(0), arg(1), arg(2), [](double c, double x, double y) { return Truth(c) ? x : y; },
            b.name);
      case BuiltinOp::kClip: {
        // positional bounds (None leaves a side open) or min= / max=
        Value x = arg(0);
        const Value* lo = args.size() > 1 ? &args[1] : nullptr;
        const Value* hi = args.size() > 2 ? &args[2] : nullptr;
        if (auto it = kw.find("min"); it != kw.end()) lo = &it->second;
        if (auto it = kw.find("max"); it != kw.end()) hi = &it->second;
        if (lo && lo->kind != Value::kNone) x = Zip(x, *lo, NpMaximum, b.name);
        if (hi && hi->kind != Value::kNone) x = Zip(x, *hi, NpMinimum, b.name);
        return x;
      }
      case BuiltinOp::kSum: return Value::Num(NumpySum(Elements(arg(0), b.name)));
      case BuiltinOp::kPySum: return Value::Num(PythonSum(Elements(arg(0), b.name)));
      case BuiltinOp::kMean: {
        const std::vector<double> xs = Elements(arg(0), b.name);
        return Value::Num(NumpySum(xs) / static_cast<double>(xs.size()));
      }
      case BuiltinOp::kProd: {
        const std::vector<double> xs = Elements(arg(0), b.name);
        double p = xs.empty() ? 1.0 : xs[0];
        for (size_t i = 1; i < xs.size(); ++i) p *= xs[i];
        return Value::Num(p);
      }
      case BuiltinOp::kMin:
      case BuiltinOp::kMax: {
        const bool is_min = b.op == BuiltinOp::kMin;
        // torch.max(a, b) is elementwise; torch.max(x, dim) gives (values, indices)
        if (b.library == Library::kTorch && args.size() == 2 && arg_exprs.size() == 2 &&
            arg_exprs[1]->type.kind != TypeKind::kInt) {
          return Zip(args[0], args[1], is_min ? NpMinimum : NpMaximum, b.name);
        }
        const std::vector<double> xs = Elements(arg(0), b.name);
        if (xs.empty()) Raises("reduction of nothing");
        double best = xs[0];
        for (size_t i = 1; i < xs.size(); ++i)
          best = is_min ? NpMinimum(best, xs[i]) : NpMaximum(best, xs[i]);
        if (call.type.kind == TypeKind::kTuple) {
          // torch: the index of the first extreme value; NaN counts as the extreme
          size_t index = 0;
          for (size_t i = 0; i < xs.size(); ++i) {
            if (std::isnan(best) ? std::isnan(xs[i]) : xs[i] == best) {
              index = i;
              break;
            }
          }
          Value t;
          t.kind = Value::kTuple;
          t.items = {Value::Num(best), Value::Num(static_cast<double>(index))};
          return t;
        }
        return Value::Num(best);
      }
      case BuiltinOp::kAll:
      case BuiltinOp::kAny: {
        const std::vector<double> xs = Elements(arg(0), b.name);
        bool r = b.op == BuiltinOp::kAll;
        for (double x : xs) r = b.op == BuiltinOp::kAll ? (r && Truth(x)) : (r || Truth(x));
        return Value::Num(r ? 1.0 : 0.0);
      }
      case BuiltinOp::kNorm: {
        double order = 2;
        constexpr size_t pos = 1;  // norm(x, ord) and x.norm(p): right after the vector
        if (args.size() > pos && args[pos].kind != Value::kNone) {
          if (auto o = ConstantArg(args[pos])) order = *o;
        }
        for (const char* k : {"ord", "p"}) {
          if (auto it = kw.find(k); it != kw.end() && it->second.kind != Value::kNone) {
            if (auto o = ConstantArg(it->second)) order = *o;
          }
        }
        const std::vector<double> xs = Elements(arg(0), b.name);
        std::vector<double> abs(xs.size());
        for (size_t i = 0; i < xs.size(); ++i) abs[i] = std::fabs(xs[i]);
        if (order == 1) return Value::Num(NumpySum(abs));
        if (std::isinf(order)) {
          double m = abs.at(0);
          for (size_t i = 1; i < abs.size(); ++i)
            m = order > 0 ? NpMaximum(m, abs[i]) : NpMinimum(m, abs[i]);
          return Value::Num(m);
        }
        if (order != 2) Unsupported(fmt::format("norm of order {}", order));
        return Value::Num(std::sqrt(Dot(xs, xs)));
      }
      case BuiltinOp::kDot: {
        const Value& a = arg(0);
        const Value& c = arg(1);
        if (a.kind != Value::kVec || c.kind != Value::kVec || a.width() != c.width())
          Unsupported("dot of non-vectors");
        return Value::Num(Dot(a.vec, c.vec));
      }
      case BuiltinOp::kCross: {
        const Value& a = arg(0);
        const Value& c = arg(1);
        if (a.kind != Value::kVec || c.kind != Value::kVec || a.width() != 3 || c.width() != 3) {
          Unsupported("cross of non-3-vectors");
        }
        const std::vector<double>& u = a.vec;
        const std::vector<double>& v = c.vec;
        return Value::Vec(
            {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]});
      }
      case BuiltinOp::kArray: {
        const Value& x = arg(0);
        if (x.kind == Value::kNum || x.kind == Value::kVec) return x;
        return Value::Vec(Elements(x, b.name));
      }
      case BuiltinOp::kStack:
      case BuiltinOp::kCat: {
        // numpy on one env's values, torch on the batched tensors (dim 0 is the batch)
        const bool torch = b.library == Library::kTorch;
        double dim = 0;
        if (auto it = kw.find(torch ? "dim" : "axis"); it != kw.end())
          dim = Scalar(it->second, "dim");
        if (args.size() > 1) dim = Scalar(arg(1), "dim");
        const Value& list = arg(0);
        if (list.kind != Value::kTuple || list.items.empty()) Unsupported("stack of a non-list");
        const bool vectors = list.items[0].kind == Value::kVec;
        const int rank = (vectors ? 1 : 0) + (torch ? 1 : 0);
        const bool stack = b.op == BuiltinOp::kStack;
        const int axes = stack ? rank + 1 : rank;
        const double at = dim < 0 ? dim + axes : dim;
        if (at < 0 || at >= axes || (torch && at == 0)) Unsupported("stack along the batch");
        for (const Value& v : list.items) {
          if (v.is_mat()) Unsupported("a stack of matrices");
        }
        if (stack && vectors) {  // a matrix: element i is row i (axis 0) or column i
          const size_t n = list.items[0].width(), k = list.items.size();
          for (const Value& v : list.items) {
            if (v.kind != Value::kVec || v.width() != n)
              Raises("stack of values of different shapes");
          }
          const bool rows = at - (torch ? 1 : 0) == 0;
          std::vector<double> out(k * n);
          for (size_t i = 0; i < k; ++i) {
            for (size_t j = 0; j < n; ++j) {
              if (rows) {
                out[i * n + j] = list.items[i].vec[j];
              } else {
                out[j * k + i] = list.items[i].vec[j];
              }
            }
          }
          return Value::Mat(std::move(out), rows ? k : n);
        }
        if (at != axes - 1) Unsupported("stack along another axis");
        std::vector<double> out;
        for (const Value& v : list.items) {
          if (stack && v.kind != Value::kNum) Raises("stack of values of different shapes");
          if (!stack && v.kind != Value::kVec) Raises("concatenation of a zero-dimensional value");
          for (size_t i = 0; i < v.width(); ++i) out.push_back(v.at(i));
        }
        return Value::Vec(std::move(out));
      }
      case BuiltinOp::kZeros:
      case BuiltinOp::kOnes: {
        const Value& n = arg(0);
        double len = 0;
        if (n.kind == Value::kNum) {
          len = n.num;
        } else if (n.kind == Value::kTuple && n.items.size() == 1 &&
                   n.items[0].kind == Value::kNum) {
          len = n.items[0].num;
        } else {
          Unsupported("zeros/ones of a shape that is not one length");
        }
        if (len < 1 || len > 100000 || len != std::floor(len)) Unsupported("zeros/ones length");
        return Value::Vec(
            std::vector<double>(static_cast<size_t>(len), b.op == BuiltinOp::kZeros ? 0.0 : 1.0));
      }
      case BuiltinOp::kZerosLike:
      case BuiltinOp::kOnesLike: {
        const double fill = b.op == BuiltinOp::kZerosLike ? 0.0 : 1.0;
        return Map(
            arg(0), [fill](double) { return fill; }, b.name);
      }
      case BuiltinOp::kPyMin:
      case BuiltinOp::kPyMax: {
        const bool is_min = b.op == BuiltinOp::kPyMin;
        std::vector<double> xs;
        if (args.size() == 1) {
          xs = Elements(args[0], b.name);
        } else {
          for (size_t i = 0; i < args.size(); ++i) xs.push_back(Scalar(args[i], b.name));
        }
        if (xs.empty()) Raises("min/max of nothing");
        double r = xs[0];
        for (size_t i = 1; i < xs.size(); ++i) r = is_min ? PyMin(r, xs[i]) : PyMax(r, xs[i]);
        return Value::Num(r);
      }
      case BuiltinOp::kLen: {
        const Value& x = arg(0);
        if (x.kind == Value::kVec) return Value::Num(static_cast<double>(x.vec.size()));
        if (x.kind == Value::kTuple) return Value::Num(static_cast<double>(x.items.size()));
        Unsupported("len of a scalar");
      }
      case BuiltinOp::kPi:
      case BuiltinOp::kE:
      case BuiltinOp::kInf:
      case BuiltinOp::kNan: Unsupported("a constant called as a function");
      case BuiltinOp::kUnsqueeze:
      case BuiltinOp::kSqueeze: {  // the shape the checker decided
        const Value& x = arg(0);
        if (call.type.kind == TypeKind::kMat) return Value::Mat(Elements(x, "unsqueeze"), 1);
        if (call.type.kind == TypeKind::kVec && x.is_mat()) return Value::Vec(x.vec);
        if (call.type.kind == TypeKind::kVec && x.kind == Value::kNum) return Value::Vec({x.num});
        if (call.type.kind != TypeKind::kVec && x.kind == Value::kVec) {
          if (x.vec.size() != 1) Unsupported("squeeze of a vector");
          return Value::Num(x.vec[0]);
        }
        return x;
      }
      case BuiltinOp::kQuatMul:
      case BuiltinOp::kQuatConjugate:
      case BuiltinOp::kQuatApply:
      case BuiltinOp::kQuatRotate:
      case BuiltinOp::kQuatRotateInverse:
      case BuiltinOp::kQuatAxis:
      case BuiltinOp::kNormalize:
      case BuiltinOp::kQuatUnit:
      case BuiltinOp::kTfApply:
      case BuiltinOp::kTensorClamp:
      case BuiltinOp::kScale:
      case BuiltinOp::kUnscale:
      case BuiltinOp::kNormalizeAngle:
      case BuiltinOp::kQuatDiffRad:
      case BuiltinOp::kGetEulerXyz:
      case BuiltinOp::kQuatFromEulerXyz:
      case BuiltinOp::kQuatFromAngleAxis: return IsaacGymHelper(b, args, kw);
    }
    Unsupported(fmt::format("builtin `{}`", b.name));
  }

  // Isaac Gym's torch_utils helpers on one env, written out from upstream's
  // formulas in their order of operations; quaternions in the task's order.
  struct Quat {
    double x, y, z, w;
  };
  Quat QuatOf(const Value& v, const char* name) const {
    if (v.kind != Value::kVec || v.vec.size() != 4)
      Unsupported(std::string(name) + " of a non-quaternion");
    const auto& q = v.vec;
    if (task_.quaternion_order == tasks::QuatOrder::kXyzw) return {q[0], q[1], q[2], q[3]};
    return {q[1], q[2], q[3], q[0]};
  }
  Value OfQuat(const Quat& q) const {
    if (task_.quaternion_order == tasks::QuatOrder::kXyzw) return Value::Vec({q.x, q.y, q.z, q.w});
    return Value::Vec({q.w, q.x, q.y, q.z});
  }
  static std::array<double, 3> Vec3(const Value& v, const char* name) {
    if (v.kind != Value::kVec || v.vec.size() != 3)
      Unsupported(std::string(name) + " of a non-3-vector");
    return {v.vec[0], v.vec[1], v.vec[2]};
  }
  static std::array<double, 3> Cross3(const std::array<double, 3>& a,
                                      const std::array<double, 3>& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  }
  static Quat QuatMul(const Quat& a, const Quat& b) {
    const double ww = (a.z + a.x) * (b.x + b.y);
    const double yy = (a.w - a.y) * (b.w + b.z);
    const double zz = (a.w + a.y) * (b.w - b.z);
    const double xx = ww + yy + zz;
    const double qq = 0.5 * (xx + (a.z - a.x) * (b.x - b.y));
    return {qq - xx + (a.x + a.w) * (b.x + b.w), qq - yy + (a.w - a.x) * (b.y + b.z),
            qq - zz + (a.z + a.y) * (b.w - b.x), qq - ww + (a.z - a.y) * (b.y - b.z)};
  }
  static std::array<double, 3> Rotate(const Quat& q, const std::array<double, 3>& v, bool inverse) {
    const double s = 2.0 * (q.w * q.w) - 1.0;
    const std::array<double, 3> u = {q.x, q.y, q.z};
    const std::array<double, 3> c = Cross3(u, v);
    const double d = q.x * v[0] + q.y * v[1] + q.z * v[2];
    std::array<double, 3> out;
    for (int k = 0; k < 3; ++k) {
      const double a = v[k] * s, b = c[k] * q.w * 2.0;
      out[k] = (inverse ? a - b : a + b) + u[k] * d * 2.0;
    }
    return out;
  }
  static std::array<double, 3> Apply(const Quat& q, const std::array<double, 3>& v) {
    const std::array<double, 3> u = {q.x, q.y, q.z};
    std::array<double, 3> t = Cross3(u, v);
    for (double& k : t) k *= 2;
    const std::array<double, 3> c = Cross3(u, t);
    return {v[0] + q.w * t[0] + c[0], v[1] + q.w * t[1] + c[1], v[2] + q.w * t[2] + c[2]};
  }
  static std::vector<double> Normalized(std::vector<double> x, double eps) {
    double sq = 0;
    for (size_t k = 0; k < x.size(); ++k) sq = k == 0 ? x[0] * x[0] : sq + x[k] * x[k];
    const double n = NpMaximum(std::sqrt(sq), eps);
    for (double& v : x) v /= n;
    return x;
  }
  static Value Vec3Value(const std::array<double, 3>& v) { return Value::Vec({v[0], v[1], v[2]}); }

  Value IsaacGymHelper(const Builtin& b, const std::vector<Value>& args,
                       const std::map<std::string, Value>& kw) {
    auto arg = [&](size_t i) -> const Value& {
      if (i >= args.size()) Unsupported(fmt::format("`{}` is missing argument {}", b.name, i));
      return args[i];
    };
    auto three = [&](const std::function<double(double, double, double)>& f) {
      const size_t n = std::max({arg(0).width(), arg(1).width(), arg(2).width()});
      const bool vec =
          arg(0).kind == Value::kVec || arg(1).kind == Value::kVec || arg(2).kind == Value::kVec;
      std::vector<double> out(n);
      for (size_t i = 0; i < n; ++i) {
        auto at = [&](const Value& v) { return v.width() == 1 ? v.at(0) : v.at(i); };
        out[i] = f(at(arg(0)), at(arg(1)), at(arg(2)));
      }
      return vec ? Value::Vec(out) : Value::Num(out[0]);
    };
    switch (b.op) {
      case BuiltinOp::kQuatMul:
        return OfQuat(QuatMul(QuatOf(arg(0), b.name), QuatOf(arg(1), b.name)));
      case BuiltinOp::kQuatConjugate: {
        const Quat q = QuatOf(arg(0), b.name);
        return OfQuat({-q.x, -q.y, -q.z, q.w});
      }
      case BuiltinOp::kQuatApply:
        return Vec3Value(Apply(QuatOf(arg(0), b.name), Vec3(arg(1), b.name)));
      case BuiltinOp::kTfApply: {
        const std::array<double, 3> r = Apply(QuatOf(arg(0), b.name), Vec3(arg(2), b.name));
        const std::array<double, 3> t = Vec3(arg(1), b.name);
        return Value::Vec({r[0] + t[0], r[1] + t[1], r[2] + t[2]});
      }
      case BuiltinOp::kQuatRotate:
      case BuiltinOp::kQuatRotateInverse:
        return Vec3Value(Rotate(QuatOf(arg(0), b.name), Vec3(arg(1), b.name),
                                b.op == BuiltinOp::kQuatRotateInverse));
      case BuiltinOp::kQuatAxis: {
        double axis = 0;
        if (args.size() > 1) axis = ConstantArg(args[1]).value_or(0);
        if (auto it = kw.find("axis"); it != kw.end()) axis = ConstantArg(it->second).value_or(0);
        std::array<double, 3> basis = {0, 0, 0};
        basis[static_cast<size_t>(axis)] = 1;
        return Vec3Value(Rotate(QuatOf(arg(0), b.name), basis, false));
      }
      case BuiltinOp::kNormalize: {
        double eps = 1e-9;
        if (args.size() > 1) eps = Scalar(args[1], b.name);
        if (auto it = kw.find("eps"); it != kw.end()) eps = Scalar(it->second, b.name);
        if (arg(0).kind != Value::kVec) Unsupported("normalize of a scalar");
        return Value::Vec(Normalized(arg(0).vec, eps));
      }
      case BuiltinOp::kQuatUnit:
        if (arg(0).kind != Value::kVec) Unsupported("quat_unit of a scalar");
        return Value::Vec(Normalized(arg(0).vec, 1e-9));
      case BuiltinOp::kTensorClamp:
        return three(
            [](double x, double lo, double hi) { return NpMaximum(NpMinimum(x, hi), lo); });
      case BuiltinOp::kScale:
        return three(
            [](double x, double lo, double hi) { return 0.5 * (x + 1.0) * (hi - lo) + lo; });
      case BuiltinOp::kUnscale:
        return three(
            [](double x, double lo, double hi) { return (2.0 * x - hi - lo) / (hi - lo); });
      case BuiltinOp::kNormalizeAngle:
        return Map(
            arg(0), [](double x) { return std::atan2(std::sin(x), std::cos(x)); }, b.name);
      case BuiltinOp::kQuatDiffRad: {
        const Quat a = QuatOf(arg(0), b.name), c = QuatOf(arg(1), b.name);
        const Quat m = QuatMul(a, {-c.x, -c.y, -c.z, c.w});
        const double n = std::sqrt(m.x * m.x + m.y * m.y + m.z * m.z);
        return Value::Num(2.0 * std::asin(NpMinimum(n, 1.0)));
      }
      case BuiltinOp::kGetEulerXyz: {
        const Quat q = QuatOf(arg(0), b.name);
        const double roll = std::atan2(2.0 * (q.w * q.x + q.y * q.z),
                                       q.w * q.w - q.x * q.x - q.y * q.y + q.z * q.z);
        const double sinp = 2.0 * (q.w * q.y - q.z * q.x);
        const double pitch = std::fabs(sinp) >= 1 ? kPi / 2.0 * NpSign(sinp) : std::asin(sinp);
        const double yaw = std::atan2(2.0 * (q.w * q.z + q.x * q.y),
                                      q.w * q.w + q.x * q.x - q.y * q.y - q.z * q.z);
        Value t;
        t.kind = Value::kTuple;
        for (double angle : {roll, pitch, yaw})
          t.items.push_back(Value::Num(Remainder(angle, 2 * kPi)));
        return t;
      }
      case BuiltinOp::kQuatFromEulerXyz: {
        const double roll = Scalar(arg(0), b.name), pitch = Scalar(arg(1), b.name),
                     yaw = Scalar(arg(2), b.name);
        const double cy = std::cos(yaw * 0.5), sy = std::sin(yaw * 0.5);
        const double cr = std::cos(roll * 0.5), sr = std::sin(roll * 0.5);
        const double cp = std::cos(pitch * 0.5), sp = std::sin(pitch * 0.5);
        return OfQuat({cy * sr * cp - sy * cr * sp, cy * cr * sp + sy * sr * cp,
                       sy * cr * cp - cy * sr * sp, cy * cr * cp + sy * sr * sp});
      }
      case BuiltinOp::kQuatFromAngleAxis: {
        const double theta = Scalar(arg(0), b.name) / 2;
        if (arg(1).kind != Value::kVec || arg(1).vec.size() != 3) Unsupported("axis of 3");
        const std::vector<double> axis = Normalized(arg(1).vec, 1e-9);
        const double s = std::sin(theta);
        const std::vector<double> q =
            Normalized({axis[0] * s, axis[1] * s, axis[2] * s, std::cos(theta)}, 1e-9);
        return OfQuat({q[0], q[1], q[2], q[3]});
      }
      default: break;
    }
    Unsupported(fmt::format("builtin `{}`", b.name));
  }

  // --- the result ---

  void Finish(const Value& ret, RefResult* result) {
    if (ret.kind == Value::kTuple && ret.items.size() == 2 && ret.items[1].kind == Value::kDict) {
      result->total = Scalar(ret.items[0], "the returned total");
      const Value& dict = ret.items[1];
      result->from_dict = true;
      for (size_t i = 0; i < dict.keys.size(); ++i) {
        const double v = Scalar(dict.items[i], "a component");
        // a key written twice keeps its first place and its last value, as in Python
        auto same = std::find_if(result->components.begin(), result->components.end(),
                                 [&](const RefComponent& c) { return c.name == dict.keys[i]; });
        if (same != result->components.end()) {
          same->value = v;
        } else {
          result->components.push_back(RefComponent{dict.keys[i], v, true});
        }
      }
      return;
    }
    // Isaac Gym's `return reward, reset`: the reward, the termination flag ignored
    const bool with_flag =
        ret.kind == Value::kTuple && ret.items.size() == 2 && ret.items[1].kind == Value::kNum;
    result->total = Scalar(with_flag ? ret.items[0] : ret, "the returned reward");
    if (!traced_) return;
    for (size_t i = 0; i < fe_.check.components.size(); ++i) {
      RefComponent c;
      c.name = fe_.check.components[i].name;
      c.known = term_values_[i].has_value();
      c.value = term_values_[i].value_or(0);
      result->components.push_back(c);
    }
  }

  const FrontEnd& fe_;
  const tasks::TaskSpec& task_;
  const std::vector<std::vector<double>>& obs_;
  const int tanh_ulps_;      // see ReferenceOptions
  const bool rewardc_tanh_;  // see ReferenceOptions
  std::map<std::string, const Function*> functions_;
  std::map<std::string, Value> module_constants_;
  std::map<std::string, const Builtin*> imported_;
  std::unordered_map<const Expr*, std::vector<size_t>> term_of_;
  std::vector<std::optional<double>> term_values_;
  bool traced_ = false;
  int call_depth_ = 0;
};

std::string Num(double x) { return fmt::format("{:.17g}", x); }

}  // namespace

RefResult ReferenceEvaluate(const FrontEnd& fe, const tasks::TaskSpec& task,
                            const std::vector<std::vector<double>>& obs,
                            const ReferenceOptions& options) {
  return Interpreter(fe, task, obs, options).Run();
}

bool SameValue(double want, double got, double rel_tol) {
  if (std::isnan(want) || std::isnan(got)) return std::isnan(want) && std::isnan(got);
  if (std::isinf(want) || std::isinf(got)) return want == got;
  if (want == got) return true;  // also +0 == -0
  return std::fabs(want - got) <= rel_tol * std::max(std::fabs(want), std::fabs(got));
}

std::string CompareOutputs(const RefResult& want, const ProgramOutputs& got, bool by_position) {
  return CompareOutputs(want, got, by_position, nullptr, nullptr);
}

std::string CompareOutputs(const RefResult& want, const ProgramOutputs& got, bool by_position,
                           const RefResult* low, const RefResult* high) {
  // a value agrees with the reference's, or lies within the runs with tanh
  // moved (low, high: the same components by position or name, when present)
  const auto bound = [&](const RefResult* r, size_t k, const std::string& name) -> const double* {
    if (r == nullptr) return nullptr;
    if (k == SIZE_MAX) return &r->total;
    for (size_t j = 0; j < r->components.size(); ++j) {
      const RefComponent& c = r->components[j];
      if (c.known && (by_position ? j == k : c.name == name)) return &c.value;
    }
    return nullptr;
  };
  const auto agree = [&](double w, double g, size_t k = SIZE_MAX, const std::string& name = "") {
    if (SameValue(w, g)) return true;
    const double* lo = bound(low, k, name);
    const double* hi = bound(high, k, name);
    if (lo == nullptr || hi == nullptr) return false;
    if (SameValue(*lo, g) || SameValue(*hi, g)) return true;
    return !std::isnan(g) && std::min(*lo, *hi) <= g && g <= std::max(*lo, *hi);
  };
  std::string out;
  if (!agree(want.total, got.total)) {
    out += fmt::format("  total: reference {}, compiled {}\n", Num(want.total), Num(got.total));
  }
  if (by_position) {
    if (want.components.size() != got.component_names.size()) {
      out += fmt::format("  {} components in the reference, {} in the program\n",
                         want.components.size(), got.component_names.size());
      return out;
    }
    for (size_t k = 0; k < want.components.size(); ++k) {
      const RefComponent& c = want.components[k];
      if (c.known && !agree(c.value, got.components[k], k, c.name)) {
        out += fmt::format("  component {} (`{}` / `{}`): reference {}, compiled {}\n", k, c.name,
                           got.component_names[k], Num(c.value), Num(got.components[k]));
      }
    }
    return out;
  }
  // by name; a dict component the executed return lacks is 0 (another return has it)
  std::map<std::string, const RefComponent*> by_name;
  for (const RefComponent& c : want.components) by_name[c.name] = &c;
  std::set<std::string> seen;
  for (size_t k = 0; k < got.component_names.size(); ++k) {
    const std::string& name = got.component_names[k];
    seen.insert(name);
    auto it = by_name.find(name);
    if (it == by_name.end()) {
      // a key of another return's dict: lowering gives it 0 on this path
      if (want.from_dict) {
        if (!SameValue(0.0, got.components[k])) {
          out += fmt::format("  component `{}`: not returned on this path, so 0; compiled {}\n",
                             name, Num(got.components[k]));
        }
        continue;
      }
      out += fmt::format("  component `{}`: in the program but not in the reference (value {})\n",
                         name, Num(got.components[k]));
      continue;
    }
    if (it->second->known && !agree(it->second->value, got.components[k], k, name)) {
      out += fmt::format("  component `{}`: reference {}, compiled {}\n", name,
                         Num(it->second->value), Num(got.components[k]));
    }
  }
  for (const RefComponent& c : want.components) {
    if (!seen.count(c.name)) {
      out += fmt::format("  component `{}`: in the reference (value {}) but not in the program\n",
                         c.name, Num(c.value));
    }
  }
  return out;
}

void FillEdgeObs(const tasks::TaskSpec& task, runtime::ObsBatch& obs, uint64_t seed,
                 bool nan_and_inf) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<double> special = {0.0, -0.0, 1.0,   -1.0,    0.5,    -2.5, 3.0,
                                 1e8, -1e8, 1e308, -1e-310, 1e-310, 2.0,  0.1};
  if (nan_and_inf) {
    special.push_back(kNan);
    special.push_back(kInf);
    special.push_back(-kInf);
  }
  const int n = obs.size();
  std::vector<int> fixed_rows = {0, 1, 2, 3, 4};
  if (nan_and_inf) {
    fixed_rows.push_back(5);
    fixed_rows.push_back(6);
  }
  for (size_t f = 0; f < task.observables.size(); ++f) {
    const tasks::Observable& o = task.observables[f];
    const auto field = obs.layout().Find(o.name);
    if (!field) continue;
    std::vector<double> v(o.dim);
    for (int e = 0; e < n; ++e) {
      const bool fixed = e < static_cast<int>(fixed_rows.size());
      for (int k = 0; k < o.dim; ++k) {
        const double sign = unit(rng) < 0.5 ? -1.0 : 1.0;
        switch (fixed ? e : -1) {
          case 0: v[k] = 0.0; break;
          case 1: v[k] = -1.0 - 2.0 * unit(rng); break;
          case 2: v[k] = sign * 1e200 * (1.0 + unit(rng)); break;
          case 3: v[k] = sign * 1e-160 * (1.0 + unit(rng)); break;
          case 4: v[k] = 1.0; break;
          case 5: v[k] = kNan; break;
          case 6: v[k] = sign * kInf; break;
          default: {
            const double r = unit(rng);
            v[k] = r < 0.65 ? normal(rng)
                   : r < 0.9
                       ? special[static_cast<size_t>(unit(rng) * special.size()) % special.size()]
                       : 20.0 * unit(rng) - 10.0;
          }
        }
      }
      // unit quaternions on most rows past the fixed ones (as simulators give them)
      if (o.kind == tasks::ObsKind::kQuaternion && !fixed && unit(rng) < 0.8) {
        double norm = 0;
        for (double& x : v) {
          x = normal(rng);
          norm += x * x;
        }
        norm = std::sqrt(norm);
        for (double& x : v) x /= norm;
      }
      obs.SetEnv(*field, e, v);
    }
  }
}

DiffSummary DiffWithReference(const FrontEnd& fe, const tasks::TaskSpec& task,
                              runtime::Program& program, const runtime::ObsBatch& obs,
                              bool components_by_position) {
  DiffSummary s;
  const int n = obs.size();
  program.set_non_finite_policy(runtime::NonFinitePolicy::kFail);  // keep NaN and inf as they are
  const std::vector<std::string>& names = program.component_names();
  std::vector<double> totals(n), comps(names.size() * n);
  program.Evaluate(obs, totals, comps);
  for (int e = 0; e < n; ++e) {
    std::vector<std::vector<double>> env_obs;
    for (const tasks::Observable& o : task.observables) {
      std::vector<double> v(o.dim, 0.0);
      if (const auto field = obs.layout().Find(o.name)) obs.GetEnv(*field, e, v);
      env_obs.push_back(std::move(v));
    }
    const RefResult want = ReferenceEvaluate(fe, task, env_obs);
    if (!want.ok()) {
      ++(want.status == RefResult::kPythonRaises ? s.python_raises : s.unsupported);
      if (s.first_skip_reason.empty()) s.first_skip_reason = want.error;
      continue;
    }
    ++s.envs;
    ProgramOutputs got;
    got.total = totals[e];
    got.component_names = names;
    for (size_t k = 0; k < names.size(); ++k) got.components.push_back(comps[k * n + e]);
    s.values += 1 + static_cast<int>(names.size());
    std::string diff = CompareOutputs(want, got, components_by_position);
    if (!diff.empty() && UsesTanh(fe)) {
      // the program's tanh is rewardc's (runtime::ops::Tanh), not libm's: within
      // kTanhUlps of it, which a comparison or % after it can make visible
      const RefResult low = ReferenceEvaluate(fe, task, env_obs, {.tanh_ulps = -kTanhUlps});
      const RefResult high = ReferenceEvaluate(fe, task, env_obs, {.tanh_ulps = kTanhUlps});
      if (low.ok() && high.ok()) {
        diff = CompareOutputs(want, got, components_by_position, &low, &high);
      }
      if (!diff.empty()) {
        // an op that is not monotone after the tanh (`tanh(x) % tiny`, a
        // floor) turns those ulps into any value: the reference with
        // rewardc's tanh then checks everything but tanh's last bits, whose
        // accuracy tests/runtime/scalar_ops_test.cc checks against tanhl
        const RefResult own = ReferenceEvaluate(fe, task, env_obs, {.rewardc_tanh = true});
        if (own.ok() && CompareOutputs(own, got, components_by_position).empty()) diff.clear();
      }
      if (diff.empty()) ++s.within_tanh_bounds;
    }
    if (!diff.empty() && s.mismatches.size() < 8000) {
      std::string inputs;
      for (size_t f = 0; f < task.observables.size(); ++f) {
        inputs +=
            fmt::format("    {} = [{}]\n", task.observables[f].name, fmt::join(env_obs[f], ", "));
      }
      s.mismatches += fmt::format("env {}:\n{}  observations:\n{}", e, diff, inputs);
    }
  }
  return s;
}

}  // namespace rewardc::compiler::testing
