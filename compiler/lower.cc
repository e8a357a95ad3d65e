#include "compiler/lower.h"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>
#include <map>
#include <optional>
#include <tuple>
#include <unordered_map>

#include <fmt/format.h>

#include "compiler/builtins.h"
#include "compiler/components.h"
#include "compiler/slice.h"
#include "runtime/scalar_ops.h"

namespace rewardc::compiler {
namespace {

using runtime::OpCode;

// --- the value graph ---------------------------------------------------------

// A scalar value during lowering: a compile-time constant, a uniform node
// (depends on parameters only) or a varying node (one value per env).
struct V {
  enum Kind : uint8_t { kConst, kUniform, kVarying } kind = kConst;
  double c = 0;     // kConst
  uint32_t id = 0;  // node index
  bool operator==(const V& o) const {
    return kind == o.kind && (kind == kConst ? std::bit_cast<uint64_t>(c) == std::bit_cast<uint64_t>(o.c) : id == o.id);
  }
};
V Const(double c) { return V{V::kConst, c, 0}; }

struct Node {
  enum Kind : uint8_t { kOp, kObs, kParam } kind = kOp;
  OpCode code = OpCode::kCopy;
  V a, b, c;
  uint32_t index = 0;  // kObs: component; kParam: param slot
  Span span;
};

struct Key {
  int kind;  // 0 varying, 1 uniform
  int code;
  uint64_t a, b, c;
  bool operator<(const Key& o) const {
    return std::tie(kind, code, a, b, c) < std::tie(o.kind, o.code, o.a, o.b, o.c);
  }
};
uint64_t Encode(const V& v) {
  return v.kind == V::kConst ? std::bit_cast<uint64_t>(v.c) ^ 0x9E3779B97F4A7C15ull
                             : (static_cast<uint64_t>(v.kind) << 40) | v.id;
}

class Graph {
 public:
  std::vector<Node> varying;
  std::vector<Node> uniform;
  std::vector<runtime::Param> params;

  V Obs(uint32_t component) {
    auto it = obs_.find(component);
    if (it != obs_.end()) return it->second;
    Node n;
    n.kind = Node::kObs;
    n.index = component;
    varying.push_back(n);
    const V v{V::kVarying, 0, static_cast<uint32_t>(varying.size() - 1)};
    obs_[component] = v;
    return v;
  }

  // The parameter for the literal at `span` (one slot per literal, even when an
  // unrolled loop lowers it several times).
  V Param(const Expr& literal, const SourceFile& src, const std::string& name, const std::string& role) {
    auto it = param_of_.find(literal.span.begin);
    if (it != param_of_.end()) return it->second;
    runtime::Param p;
    const LineCol pos = src.Position(literal.span.begin);
    p.name = name.empty() ? fmt::format("{}@{}:{}", role, pos.line, pos.column) : name;
    for (const runtime::Param& q : params) {  // names are unique
      if (q.name == p.name) p.name = fmt::format("{}@{}:{}", p.name, pos.line, pos.column);
    }
    p.role = role;
    p.value = p.original = literal.number;
    p.is_int = literal.is_int;
    p.begin = literal.span.begin;
    p.end = literal.span.end;
    p.line = pos.line;
    p.column = pos.column;
    params.push_back(p);
    Node n;
    n.kind = Node::kParam;
    n.index = static_cast<uint32_t>(params.size() - 1);
    n.span = literal.span;
    uniform.push_back(n);
    const V v{V::kUniform, 0, static_cast<uint32_t>(uniform.size() - 1)};
    param_of_[literal.span.begin] = v;
    return v;
  }

  // The parameter a value is, if it is one directly.
  runtime::Param* AsParam(const V& v) {
    if (v.kind != V::kUniform || uniform[v.id].kind != Node::kParam) return nullptr;
    return &params[uniform[v.id].index];
  }

  V Op(OpCode code, V a, V b = Const(0), V c = Const(0), Span span = {}) {
    const int k = runtime::Arity(code);
    if (k < 2) b = Const(0);
    if (k < 3) c = Const(0);
    // folding
    if (a.kind == V::kConst && b.kind == V::kConst && c.kind == V::kConst) {
      return Const(runtime::ApplyScalar(code, a.c, b.c, c.c));
    }
    if (code == OpCode::kSelect) {
      if (a.kind == V::kConst) return a.c != 0 ? b : c;
      if (b == c) return b;
    }
    if (code == OpCode::kCopy) return a;
    const bool is_uniform = a.kind != V::kVarying && b.kind != V::kVarying && c.kind != V::kVarying;
    const Key key{is_uniform ? 1 : 0, static_cast<int>(code), Encode(a), Encode(b), Encode(c)};
    auto it = memo_.find(key);
    if (it != memo_.end()) return it->second;  // common subexpression
    Node n;
    n.code = code;
    n.a = a;
    n.b = b;
    n.c = c;
    n.span = span;
    std::vector<Node>& list = is_uniform ? uniform : varying;
    list.push_back(n);
    const V v{is_uniform ? V::kUniform : V::kVarying, 0, static_cast<uint32_t>(list.size() - 1)};
    memo_[key] = v;
    return v;
  }

 private:
  std::map<Key, V> memo_;
  std::unordered_map<uint32_t, V> obs_;
  std::unordered_map<uint32_t, V> param_of_;
};

// --- lowered values ------------------------------------------------------------

struct LVal {
  enum Kind { kNum, kTuple, kDict, kNone } kind = kNum;
  std::vector<V> c;  // kNum: the components (1 for a scalar)
  bool vec = false;  // kNum: a vector (even of length 1)
  std::vector<LVal> elems;                         // kTuple
  std::vector<std::string> keys;  // kDict: the keys, in order
  std::vector<LVal> values;       // kDict: the value of each key
  const Expr* def = nullptr;  // the expression last assigned (components see through it)

  static LVal None() {
    LVal l;
    l.kind = kNone;
    return l;
  }
  static LVal Scalar(V v) {
    LVal l;
    l.c = {v};
    return l;
  }
  static LVal Vec(std::vector<V> c) {
    LVal l;
    l.c = std::move(c);
    l.vec = true;
    return l;
  }
  bool same(const LVal& o) const {
    if (kind != o.kind || c.size() != o.c.size() || elems.size() != o.elems.size() || keys.size() != o.keys.size()) {
      return false;
    }
    for (size_t i = 0; i < c.size(); ++i) {
      if (!(c[i] == o.c[i])) return false;
    }
    for (size_t i = 0; i < elems.size(); ++i) {
      if (!elems[i].same(o.elems[i])) return false;
    }
    for (size_t i = 0; i < keys.size(); ++i) {
      if (keys[i] != o.keys[i] || !values[i].same(o.values[i])) return false;
    }
    return true;
  }
};

using Env = std::map<std::string, LVal>;

// The state of lowering a block: the variables, and which envs have returned.
struct Flow {
  Env env;
  std::optional<V> ret_mask;  // 1 where the env has returned (none: no env yet)
  LVal ret;                   // the returned value where ret_mask is 1
  bool returned_all = false;  // every path has returned
};

class Lowerer {
 public:
  Lowerer(const Module& module, const CheckResult& check, const SourceFile& src, const tasks::TaskSpec& task,
          const runtime::ObsLayout& layout)
      : module_(module), check_(check), src_(src), task_(task), layout_(layout) {}

  // A standalone value: plus - minus.
  std::unique_ptr<runtime::Program> RunDifference(const Expr& plus, const Expr* minus) {
    Flow flow;
    LVal a = LowerExpr(plus, flow, "constant");
    if (minus != nullptr) {
      const LVal b = LowerExpr(*minus, flow, "constant");
      a = Map2(a, b, [&](V x, V y) { return g_.Op(OpCode::kSub, x, y, Const(0), plus.span); });
    }
    flow.ret = a;
    flow.ret_mask = Const(1);
    return Emit(flow);
  }

  std::unique_ptr<runtime::Program> Run() {
    for (const auto& fn : module_.functions) functions_[fn->name] = fn.get();
    for (const StmtPtr& s : module_.other) {
      if (s->kind == StmtKind::kAssign && s->targets.size() == 1 && s->targets[0]->kind == ExprKind::kName) {
        role_name_ = IsLiteral(*s->value) ? s->targets[0]->text : "";
        Flow dummy;
        module_constants_[s->targets[0]->text] = LowerExpr(*s->value, dummy, "constant");
        role_name_.clear();
      }
    }
    const Function& fn = *check_.entry;
    Flow flow;
    for (const Param& p : fn.params) {
      if (const tasks::Observable* o = task_.FindObservable(p.name)) {
        flow.env[p.name] = ObservableValue(*o);
      } else if (p.default_value) {
        role_name_ = IsLiteral(*p.default_value) ? p.name : "";
        flow.env[p.name] = LowerExpr(*p.default_value, flow, "constant");
        role_name_.clear();
      }
    }
    LowerBlock(fn.body, flow);
    return Emit(flow);
  }

 private:
  // --- observables and literals ---

  LVal ObservableValue(const tasks::Observable& o) {
    const int field = *layout_.Find(o.name);
    const runtime::ObsField& f = layout_.fields()[field];
    std::vector<V> comps;
    for (int k = 0; k < f.dim; ++k) comps.push_back(g_.Obs(static_cast<uint32_t>(f.offset + k)));
    if (o.kind == tasks::ObsKind::kScalar) return LVal::Scalar(comps[0]);
    return LVal::Vec(comps);
  }

  LVal Lookup(const std::string& name, Flow& flow) {
    if (auto it = flow.env.find(name); it != flow.env.end()) return it->second;
    if (auto it = module_constants_.find(name); it != module_constants_.end()) return it->second;
    if (const tasks::Observable* o = task_.FindObservable(name)) return ObservableValue(*o);
    return LVal::Scalar(Const(std::nan("")));  // the checker rules this out
  }

  // --- statements ---

  // `1.0` or `-1.0`: the value a named constant is assigned
  static bool IsLiteral(const Expr& e) {
    return e.kind == ExprKind::kNumber ||
           (e.kind == ExprKind::kUnary && e.args[0]->kind == ExprKind::kNumber);
  }

  void LowerBlock(const Block& block, Flow& flow) {
    for (const StmtPtr& s : block) {
      if (flow.returned_all) return;
      LowerStmt(*s, flow);
    }
  }

  void Bind(const Expr& target, LVal value, const Expr* def, Flow& flow) {
    if (target.kind == ExprKind::kName) {
      value.def = def;
      flow.env[target.text] = std::move(value);
      return;
    }
    if (target.kind == ExprKind::kTuple || target.kind == ExprKind::kList) {
      const bool from_literal = def && (def->kind == ExprKind::kTuple || def->kind == ExprKind::kList);
      for (size_t i = 0; i < target.args.size(); ++i) {
        LVal part;
        if (value.kind == LVal::kTuple && i < value.elems.size()) {
          part = value.elems[i];
        } else if (value.kind == LVal::kNum && i < value.c.size()) {
          part = LVal::Scalar(value.c[i]);
        }
        Bind(*target.args[i], part, from_literal && i < def->args.size() ? def->args[i].get() : nullptr, flow);
      }
    }
  }

  void LowerStmt(const Stmt& s, Flow& flow) {
    switch (s.kind) {
      case StmtKind::kAssign: {
        // a literal assigned to a name is a parameter with that name
        if (s.targets.size() == 1 && s.targets[0]->kind == ExprKind::kName && IsLiteral(*s.value)) {
          role_name_ = s.targets[0]->text;
        }
        LVal v = LowerExpr(*s.value, flow, "constant");
        role_name_.clear();
        for (const ExprPtr& t : s.targets) Bind(*t, v, s.value.get(), flow);
        return;
      }
      case StmtKind::kAnnAssign:
        if (s.value) {
          role_name_ = s.targets[0]->kind == ExprKind::kName && IsLiteral(*s.value) ? s.targets[0]->text : "";
          LVal v = LowerExpr(*s.value, flow, "constant");
          role_name_.clear();
          Bind(*s.targets[0], v, s.value.get(), flow);
        }
        return;
      case StmtKind::kAugAssign: {
        const LVal lhs = Lookup(s.targets[0]->text, flow);
        const LVal rhs = LowerExpr(*s.value, flow, RoleFor(s.op));
        Bind(*s.targets[0], Arith(s.op, lhs, rhs, s.span), nullptr, flow);
        return;
      }
      case StmtKind::kIf: {
        const V c = Truth(LowerExpr(*s.value, flow, "threshold").c[0]);
        Flow then_flow = flow;
        LowerBlock(s.body, then_flow);
        Flow else_flow = flow;
        LowerBlock(s.orelse, else_flow);
        flow = MergeFlows(c, std::move(then_flow), std::move(else_flow), s.span);
        return;
      }
      case StmtKind::kFor: {
        std::vector<LVal> items;
        const Expr& iter = *s.value;
        if (iter.kind == ExprKind::kCall && iter.args[0]->kind == ExprKind::kName && iter.args[0]->text == "range") {
          std::vector<double> b;
          // bounds over an outer loop's variable (`range(i)`) differ per iteration: see IndexValue
          for (size_t i = 1; i < iter.args.size(); ++i) {
            b.push_back(IndexValue(*iter.args[i], flow).value_or(iter.args[i]->type.constant.value_or(0)));
          }
          const double start = b.size() >= 2 ? b[0] : 0, stop = b.size() >= 2 ? b[1] : b[0];
          const double step = b.size() == 3 ? b[2] : 1;
          for (double v = start; step > 0 ? v < stop : v > stop; v += step) items.push_back(LVal::Scalar(Const(v)));
        } else {
          const LVal seq = LowerExpr(iter, flow, "constant");
          if (seq.kind == LVal::kTuple) items = seq.elems;
          for (const V& v : seq.c) items.push_back(LVal::Scalar(v));
        }
        for (LVal& item : items) {
          if (flow.returned_all) break;
          Bind(*s.targets[0], item, nullptr, flow);
          LowerBlock(s.body, flow);
        }
        return;
      }
      case StmtKind::kReturn: {
        LVal v = s.value ? LowerExpr(*s.value, flow, "constant") : LVal::None();
        if (!flow.ret_mask) {
          flow.ret = std::move(v);
        } else {
          flow.ret = SelectL(*flow.ret_mask, flow.ret, v, s.span);
        }
        flow.ret_mask = Const(1);
        flow.returned_all = true;
        if (&s == last_return_) {
          defs_at_return_.clear();
          for (const auto& [name, val] : flow.env) defs_at_return_[name] = val.def;
        }
        return;
      }
      default:
        return;  // pass, docstrings, bare expressions: no effect on the reward
    }
  }

  Flow MergeFlows(V c, Flow t, Flow e, Span span) {
    Flow out;
    if (t.returned_all && e.returned_all) {
      out.returned_all = true;
    } else if (t.returned_all) {
      out.env = e.env;
    } else if (e.returned_all) {
      out.env = t.env;
    } else {
      out.env = t.env;
      for (auto& [name, ev] : e.env) {
        auto it = out.env.find(name);
        if (it == out.env.end()) {
          out.env[name] = ev;
        } else if (!it->second.same(ev)) {
          LVal merged = SelectL(c, it->second, ev, span);
          merged.def = nullptr;  // two definitions reach here
          it->second = merged;
        }
      }
    }
    if (t.ret_mask || e.ret_mask) {
      const V tm = t.ret_mask ? *t.ret_mask : Const(0);
      const V em = e.ret_mask ? *e.ret_mask : Const(0);
      out.ret_mask = g_.Op(OpCode::kSelect, c, tm, em, span);
      const LVal& tr = t.ret_mask ? t.ret : e.ret;
      const LVal& er = e.ret_mask ? e.ret : t.ret;
      out.ret = SelectL(c, tr, er, span);
    }
    return out;
  }

  // c ? a : b, component by component (scalars broadcast)
  LVal SelectL(V c, const LVal& a, const LVal& b, Span span) {
    if (a.kind == LVal::kTuple && b.kind == LVal::kTuple) {
      LVal out;
      out.kind = LVal::kTuple;
      for (size_t i = 0; i < a.elems.size() && i < b.elems.size(); ++i) out.elems.push_back(SelectL(c, a.elems[i], b.elems[i], span));
      return out;
    }
    if (a.kind == LVal::kDict || b.kind == LVal::kDict) {
      LVal out;
      out.kind = LVal::kDict;
      auto find = [](const LVal& d, const std::string& k) -> const LVal* {
        for (size_t i = 0; i < d.keys.size(); ++i) {
          if (d.keys[i] == k) return &d.values[i];
        }
        return nullptr;
      };
      const LVal zero = LVal::Scalar(Const(0));
      for (size_t i = 0; i < a.keys.size(); ++i) {
        const LVal* bv = find(b, a.keys[i]);
        out.keys.push_back(a.keys[i]);
        out.values.push_back(SelectL(c, a.values[i], bv ? *bv : zero, span));
      }
      for (size_t i = 0; i < b.keys.size(); ++i) {
        if (find(a, b.keys[i])) continue;
        out.keys.push_back(b.keys[i]);
        out.values.push_back(SelectL(c, zero, b.values[i], span));
      }
      return out;
    }
    if (a.kind != LVal::kNum || b.kind != LVal::kNum) return a.kind == LVal::kNone ? b : a;
    return Map2(a, b, [&](V x, V y) { return g_.Op(OpCode::kSelect, c, x, y, span); });
  }

  template <class F>
  LVal Map2(const LVal& a, const LVal& b, F f) {
    const size_t n = std::max(a.c.size(), b.c.size());
    std::vector<V> out;
    out.reserve(n);
    for (size_t i = 0; i < n; ++i) out.push_back(f(a.c[a.c.size() == 1 ? 0 : i], b.c[b.c.size() == 1 ? 0 : i]));
    LVal l;
    l.c = std::move(out);
    l.vec = a.vec || b.vec;
    return l;
  }
  template <class F>
  LVal Map1(const LVal& a, F f) {
    LVal l;
    for (const V& v : a.c) l.c.push_back(f(v));
    l.vec = a.vec;
    return l;
  }

  V Truth(V v) { return g_.Op(OpCode::kTruth, v); }

  static const char* RoleFor(Op op) {
    switch (op) {
      case Op::kMul: case Op::kDiv: return "weight";
      case Op::kAdd: case Op::kSub: return "offset";
      case Op::kPow: return "exponent";
      default: return "constant";
    }
  }

  LVal Arith(Op op, const LVal& a, const LVal& b, Span span) {
    OpCode code;
    switch (op) {
      case Op::kAdd: code = OpCode::kAdd; break;
      case Op::kSub: code = OpCode::kSub; break;
      case Op::kMul: code = OpCode::kMul; break;
      case Op::kDiv: code = OpCode::kDiv; break;
      case Op::kFloorDiv: code = OpCode::kFloorDiv; break;
      case Op::kMod: code = OpCode::kMod; break;
      case Op::kPow: code = OpCode::kPow; break;
      case Op::kBitAnd: code = OpCode::kAnd; break;
      case Op::kBitOr: code = OpCode::kOr; break;
      case Op::kBitXor: code = OpCode::kXor; break;
      case Op::kMatMul: return LVal::Scalar(Dot(a.c, b.c, span));
      default: code = OpCode::kAdd; break;
    }
    return Map2(a, b, [&](V x, V y) { return g_.Op(code, x, y, Const(0), span); });
  }

  // numpy's summation order: sequential below 8 terms, else eight running sums
  // combined pairwise (numpy's pairwise_sum for blocks up to 128).
  // True when v can never be -0 (a sum starting with it is never -0).
  bool NeverNegativeZero(V v) const {
    if (v.kind == V::kConst) return !std::signbit(v.c);
    const Node& n = v.kind == V::kUniform ? g_.uniform[v.id] : g_.varying[v.id];
    if (n.kind != Node::kOp) return false;
    switch (n.code) {
      case OpCode::kAbs: case OpCode::kSquare: case OpCode::kExp:
      case OpCode::kLt: case OpCode::kLe: case OpCode::kGt: case OpCode::kGe: case OpCode::kEq: case OpCode::kNe:
      case OpCode::kAnd: case OpCode::kOr: case OpCode::kXor: case OpCode::kNot: case OpCode::kTruth:
        return true;
      case OpCode::kMul: return n.a == n.b;  // x * x
      default: return false;
    }
  }

  // numpy's sums (np.sum, np.mean, np.dot through BLAS) and Python's sum()
  // start from +0, so a sum of negative zeros is +0 where adding the terms
  // alone gives -0 (and 1 / sum would be -inf instead of inf). One add of 0
  // restores the sign; it is left out when the first term is never -0.
  V Sum(const std::vector<V>& xs, Span span) {
    if (xs.empty()) return Const(0);
    const V s = SumTerms(xs, span);
    return NeverNegativeZero(xs[0]) ? s : g_.Op(OpCode::kAdd, Const(0), s, Const(0), span);
  }

  V SumTerms(const std::vector<V>& xs, Span span) {
    if (xs.size() < 8) {
      V acc = xs[0];
      for (size_t i = 1; i < xs.size(); ++i) acc = g_.Op(OpCode::kAdd, acc, xs[i], Const(0), span);
      return acc;
    }
    V r[8];
    for (int k = 0; k < 8; ++k) r[k] = xs[k];
    size_t i = 8;
    for (; i + 8 <= xs.size(); i += 8) {
      for (int k = 0; k < 8; ++k) r[k] = g_.Op(OpCode::kAdd, r[k], xs[i + k], Const(0), span);
    }
    auto add = [&](V x, V y) { return g_.Op(OpCode::kAdd, x, y, Const(0), span); };
    V res = add(add(add(r[0], r[1]), add(r[2], r[3])), add(add(r[4], r[5]), add(r[6], r[7])));
    for (; i < xs.size(); ++i) res = add(res, xs[i]);
    return res;
  }
  V Dot(const std::vector<V>& a, const std::vector<V>& b, Span span) {
    std::vector<V> prods;
    for (size_t i = 0; i < a.size() && i < b.size(); ++i) prods.push_back(g_.Op(OpCode::kMul, a[i], b[i], Const(0), span));
    return Sum(prods, span);
  }
  V Fold(OpCode code, const std::vector<V>& xs, Span span) {
    V acc = xs.empty() ? Const(0) : xs[0];
    for (size_t i = 1; i < xs.size(); ++i) acc = g_.Op(code, acc, xs[i], Const(0), span);
    return acc;
  }

  // --- expressions ---

  // `role` says what a literal directly below would be (weight, threshold, ...).
  LVal LowerExpr(const Expr& e, Flow& flow, const char* role) {
    LVal v = LowerInner(e, flow, role);
    memo_[&e] = v;
    return v;
  }

  // A literal (or a variable holding one) that only now shows its role: keep the
  // most informative role.
  void Refine(const LVal& v, const char* role) {
    if (v.kind != LVal::kNum || v.c.size() != 1) return;
    if (runtime::Param* p = g_.AsParam(v.c[0])) {
      if (p->role == "constant") p->role = role;
    }
  }

  LVal LowerInner(const Expr& e, Flow& flow, const char* role) {
    switch (e.kind) {
      case ExprKind::kNumber: {
        std::string r = role;
        if (r == "offset" && e.number > 0 && e.number < 1e-3) r = "epsilon";
        return LVal::Scalar(g_.Param(e, src_, role_name_, r));
      }
      case ExprKind::kBool:
        return LVal::Scalar(Const(e.number));
      case ExprKind::kNone:
        return LVal::None();
      case ExprKind::kString:
        return LVal::None();
      case ExprKind::kName:
        // a builtin constant imported by name (`from math import pi`): the
        // checker's value; every other name is a variable, constant or observable
        if (e.type.constant && !flow.env.count(e.text) && !module_constants_.count(e.text) &&
            task_.FindObservable(e.text) == nullptr) {
          return LVal::Scalar(Const(*e.type.constant));
        }
        return Lookup(e.text, flow);
      case ExprKind::kAttribute: {
        // np.pi, math.e: the checker's value. Only for modules: the constant
        // facts of a value (`(x - x).T` is 0 by W0201) hold for finite inputs
        // only, so `.T` and `.real` lower their base.
        if (e.type.constant && e.args[0]->type.kind == TypeKind::kModule) {
          return LVal::Scalar(Const(*e.type.constant));
        }
        if (e.args[0]->kind == ExprKind::kName && e.args[0]->text == "self") {
          // accepted only as an observable (the checker reported it)
          if (const tasks::Observable* o = task_.FindObservable(e.text)) return ObservableValue(*o);
        }
        return LowerExpr(*e.args[0], flow, role);  // x.T, x.real
      }
      case ExprKind::kUnary: {
        const LVal a = LowerExpr(*e.args[0], flow, role);
        if (e.op == Op::kPos) return a;
        if (e.op == Op::kInvert) return Map1(a, [&](V x) { return g_.Op(OpCode::kNot, x, Const(0), Const(0), e.span); });
        return Map1(a, [&](V x) { return g_.Op(OpCode::kNeg, x, Const(0), Const(0), e.span); });
      }
      case ExprKind::kBinary: {
        const char* r = RoleFor(e.op);
        const LVal a = LowerExpr(*e.args[0], flow, e.op == Op::kPow ? "constant" : r);
        const LVal b = LowerExpr(*e.args[1], flow, r);
        Refine(a, e.op == Op::kPow ? "constant" : r);
        Refine(b, r);
        return Arith(e.op, a, b, e.span);
      }
      case ExprKind::kCompare: {
        std::vector<LVal> vals;
        for (const ExprPtr& a : e.args) {
          vals.push_back(LowerExpr(*a, flow, "threshold"));
          Refine(vals.back(), "threshold");
        }
        LVal acc;
        for (size_t i = 0; i < e.ops.size(); ++i) {
          OpCode code = OpCode::kEq;
          switch (e.ops[i]) {
            case Op::kLt: code = OpCode::kLt; break;
            case Op::kLe: code = OpCode::kLe; break;
            case Op::kGt: code = OpCode::kGt; break;
            case Op::kGe: code = OpCode::kGe; break;
            case Op::kEq: code = OpCode::kEq; break;
            case Op::kNe: code = OpCode::kNe; break;
            default: break;
          }
          LVal pair = Map2(vals[i], vals[i + 1], [&](V x, V y) { return g_.Op(code, x, y, Const(0), e.span); });
          acc = i == 0 ? pair : Map2(acc, pair, [&](V x, V y) { return g_.Op(OpCode::kAnd, x, y, Const(0), e.span); });
        }
        return acc;
      }
      case ExprKind::kAnd:
      case ExprKind::kOr: {
        bool all_bool = true;
        for (const ExprPtr& a : e.args) all_bool = all_bool && a->type.kind == TypeKind::kBool;
        V acc = LowerExpr(*e.args[0], flow, "threshold").c[0];
        for (size_t i = 1; i < e.args.size(); ++i) {
          const V x = LowerExpr(*e.args[i], flow, "threshold").c[0];
          if (all_bool) {
            acc = g_.Op(e.kind == ExprKind::kAnd ? OpCode::kAnd : OpCode::kOr, acc, x, Const(0), e.span);
          } else if (e.kind == ExprKind::kAnd) {  // Python: a and b is a if a is false, else b
            acc = g_.Op(OpCode::kSelect, acc, x, acc, e.span);
          } else {  // a or b is a if a is true, else b
            acc = g_.Op(OpCode::kSelect, acc, acc, x, e.span);
          }
        }
        return LVal::Scalar(acc);
      }
      case ExprKind::kNot:
        return LVal::Scalar(g_.Op(OpCode::kNot, LowerExpr(*e.args[0], flow, "threshold").c[0], Const(0), Const(0), e.span));
      case ExprKind::kIfExp: {
        const V c = LowerExpr(*e.args[0], flow, "threshold").c[0];
        const LVal a = LowerExpr(*e.args[1], flow, "constant");
        const LVal b = LowerExpr(*e.args[2], flow, "constant");
        return SelectL(c, a, b, e.span);
      }
      case ExprKind::kTuple:
      case ExprKind::kList: {
        LVal t;
        t.kind = LVal::kTuple;
        for (const ExprPtr& a : e.args) t.elems.push_back(LowerExpr(*a, flow, role));
        return t;
      }
      case ExprKind::kDict: {
        LVal d;
        d.kind = LVal::kDict;
        for (size_t i = 0; i + 1 < e.args.size(); i += 2) {
          LVal value = LowerExpr(*e.args[i + 1], flow, "constant");
          // a key written twice keeps its first place and its last value (a Python dict)
          auto same = std::find(d.keys.begin(), d.keys.end(), e.args[i]->text);
          if (same != d.keys.end()) {
            d.values[same - d.keys.begin()] = std::move(value);
            continue;
          }
          d.keys.push_back(e.args[i]->text);
          d.values.push_back(std::move(value));
        }
        return d;
      }
      case ExprKind::kSubscript:
        return LowerSubscript(e, flow);
      case ExprKind::kCall:
        return LowerCall(e, flow);
      default:
        return LVal::Scalar(Const(std::nan("")));  // rejected by the checker
    }
  }

  // The value of a constant index or slice bound. The checker annotates an
  // expression once, so over a loop variable its annotation holds a single
  // iteration's value; names are read from the flow (the iteration being
  // unrolled) instead. Literals are not lowered here: they are no parameters.
  std::optional<double> IndexValue(const Expr& x, Flow& flow) {
    switch (x.kind) {
      case ExprKind::kNumber: return x.number;
      case ExprKind::kName: {
        const LVal v = Lookup(x.text, flow);
        if (v.kind == LVal::kNum && v.c.size() == 1 && v.c[0].kind == V::kConst) return v.c[0].c;
        break;
      }
      case ExprKind::kUnary: {
        const std::optional<double> a = IndexValue(*x.args[0], flow);
        if (a && x.op == Op::kNeg) return -*a;
        if (a && x.op == Op::kPos) return a;
        break;
      }
      case ExprKind::kBinary: {
        const std::optional<double> a = IndexValue(*x.args[0], flow), b = IndexValue(*x.args[1], flow);
        if (!a || !b) break;
        switch (x.op) {
          case Op::kAdd: return *a + *b;
          case Op::kSub: return *a - *b;
          case Op::kMul: return *a * *b;
          case Op::kFloorDiv: return runtime::ops::FloorDiv(*a, *b);
          case Op::kMod: return runtime::ops::Mod(*a, *b);
          default: break;
        }
        break;
      }
      default: break;
    }
    return x.type.constant;
  }

  // An index or slice bound as a long. Past 2^53 it is clamped there (a
  // slice clamps it to the vector anyway; the checker rejects such indices);
  // NaN, which no valid program has, is not converted.
  static long ToLong(std::optional<double> v) {
    constexpr double kBig = 9007199254740992.0;  // 2^53
    const double x = v.value_or(0);
    if (std::isnan(x)) return 0;
    return static_cast<long>(std::clamp(x, -kBig, kBig));
  }

  LVal LowerSubscript(const Expr& e, Flow& flow) {
    const LVal base = LowerExpr(*e.args[0], flow, "constant");
    std::vector<const Expr*> idx;
    for (size_t i = 1; i < e.args.size(); ++i) idx.push_back(e.args[i].get());
    while (idx.size() > 1 && (idx[0]->kind == ExprKind::kEllipsis ||
                              (idx[0]->kind == ExprKind::kSlice && !idx[0]->args[0] && !idx[0]->args[1] && !idx[0]->args[2]))) {
      idx.erase(idx.begin());
    }
    const Expr& index = *idx[0];
    if (base.kind == LVal::kTuple) {
      long k = ToLong(IndexValue(index, flow));
      if (k < 0) k += static_cast<long>(base.elems.size());
      return base.elems[k];
    }
    const long n = static_cast<long>(base.c.size());
    if (index.kind == ExprKind::kEllipsis) return base;
    if (index.kind == ExprKind::kSlice) {
      if (!base.vec) return base;  // x[:] of a scalar
      long b[3] = {0, n, 1};
      bool given[3] = {false, false, false};
      for (int i = 0; i < 3; ++i) {
        if (index.args[i]) {
          b[i] = ToLong(IndexValue(*index.args[i], flow));
          given[i] = true;
        }
      }
      const long step = b[2];
      std::vector<V> out;
      for (long k : SliceIndices(n, given[0] ? std::optional<long>(b[0]) : std::nullopt,
                                 given[1] ? std::optional<long>(b[1]) : std::nullopt, step)) {
        out.push_back(base.c[k]);
      }
      return LVal::Vec(out);
    }
    long k = ToLong(IndexValue(index, flow));
    if (k < 0) k += n;
    return LVal::Scalar(base.c[std::clamp(k, 0L, n - 1)]);
  }

  LVal LowerCall(const Expr& call, Flow& flow) {
    const Expr& callee = *call.args[0];
    if (callee.type.kind == TypeKind::kFunction) return CallUser(*callee.type.function, call, flow);
    const Builtin& b = *callee.type.builtin;
    std::vector<LVal> args;
    if (b.library == Library::kMethod) args.push_back(LowerExpr(*callee.args[0], flow, "constant"));
    const char* role = (b.rule == ShapeRule::kElementwise3 || b.rule == ShapeRule::kVariadicMinMax) ? "bound" : "constant";
    for (size_t i = 1; i < call.args.size(); ++i) {
      args.push_back(LowerExpr(*call.args[i], flow, role));
      Refine(args.back(), role);
    }
    auto kwarg = [&](const char* name) -> const Expr* {
      for (size_t k = 0; k < call.keywords.size(); ++k) {
        if (call.keywords[k] == name) return call.kwargs[k].get();
      }
      return nullptr;
    };
    const Span sp = call.span;
    auto un = [&](OpCode code) { return Map1(args[0], [&](V x) { return g_.Op(code, x, Const(0), Const(0), sp); }); };
    auto bin = [&](OpCode code) { return Map2(args[0], args[1], [&](V x, V y) { return g_.Op(code, x, y, Const(0), sp); }); };
    switch (b.op) {
      case BuiltinOp::kAbs: return un(OpCode::kAbs);
      case BuiltinOp::kExp: return un(OpCode::kExp);
      case BuiltinOp::kLog: return un(OpCode::kLog);
      case BuiltinOp::kLog2: return un(OpCode::kLog2);
      case BuiltinOp::kLog10: return un(OpCode::kLog10);
      case BuiltinOp::kLog1p: return un(OpCode::kLog1p);
      case BuiltinOp::kExpm1: return un(OpCode::kExpm1);
      case BuiltinOp::kSqrt: return un(OpCode::kSqrt);
      case BuiltinOp::kSquare: return un(OpCode::kSquare);
      case BuiltinOp::kTanh: return un(OpCode::kTanh);
      case BuiltinOp::kSinh: return un(OpCode::kSinh);
      case BuiltinOp::kCosh: return un(OpCode::kCosh);
      case BuiltinOp::kSin: return un(OpCode::kSin);
      case BuiltinOp::kCos: return un(OpCode::kCos);
      case BuiltinOp::kTan: return un(OpCode::kTan);
      case BuiltinOp::kArcsin: return un(OpCode::kArcsin);
      case BuiltinOp::kArccos: return un(OpCode::kArccos);
      case BuiltinOp::kArctan: return un(OpCode::kArctan);
      case BuiltinOp::kSign: return un(OpCode::kSign);
      case BuiltinOp::kFloor: return un(OpCode::kFloor);
      case BuiltinOp::kCeil: return un(OpCode::kCeil);
      case BuiltinOp::kRound: return un(OpCode::kRound);
      case BuiltinOp::kSigmoid: return un(OpCode::kSigmoid);
      case BuiltinOp::kRelu: return un(OpCode::kRelu);
      case BuiltinOp::kNegative: return un(OpCode::kNeg);
      case BuiltinOp::kReciprocal: return un(OpCode::kReciprocal);
      case BuiltinOp::kDeg2Rad: return un(OpCode::kDeg2Rad);
      case BuiltinOp::kRad2Deg: return un(OpCode::kRad2Deg);
      case BuiltinOp::kIsNan: return un(OpCode::kIsNan);
      case BuiltinOp::kIsInf: return un(OpCode::kIsInf);
      case BuiltinOp::kIsFinite: return un(OpCode::kIsFinite);
      case BuiltinOp::kLogicalNot: return un(OpCode::kNot);
      case BuiltinOp::kBool: return un(OpCode::kTruth);
      case BuiltinOp::kFloat:
        if (call.type.constant && args[0].kind != LVal::kNum) return LVal::Scalar(Const(*call.type.constant));
        return args[0];
      case BuiltinOp::kArctan2: return bin(OpCode::kArctan2);
      case BuiltinOp::kMinimum: return bin(OpCode::kMinimum);
      case BuiltinOp::kMaximum: return bin(OpCode::kMaximum);
      case BuiltinOp::kPow: return bin(OpCode::kPow);
      case BuiltinOp::kHypot: return bin(OpCode::kHypot);
      case BuiltinOp::kCopysign: return bin(OpCode::kCopysign);
      case BuiltinOp::kFmod: return bin(OpCode::kFmod);
      case BuiltinOp::kLogicalAnd: return bin(OpCode::kAnd);
      case BuiltinOp::kLogicalOr: return bin(OpCode::kOr);
      case BuiltinOp::kLogicalXor: return bin(OpCode::kXor);
      case BuiltinOp::kFullLike: {  // numpy broadcasts the fill value to x's shape
        LVal out = args[0];
        const std::vector<V>& fill = args[1].c;
        for (size_t i = 0; i < out.c.size(); ++i) out.c[i] = fill[fill.size() == 1 ? 0 : i];
        return out;
      }
      case BuiltinOp::kWhere: {
        const LVal& c = args[0];
        const LVal ab = Map2(args[1], args[2], [](V x, V) { return x; });  // broadcast shape of a, b
        const size_t n = std::max(c.c.size(), ab.c.size());
        LVal out;
        out.vec = c.vec || args[1].vec || args[2].vec;
        for (size_t i = 0; i < n; ++i) {
          auto at = [&](const LVal& l) { return l.c[l.c.size() == 1 ? 0 : i]; };
          out.c.push_back(g_.Op(OpCode::kSelect, at(c), at(args[1]), at(args[2]), sp));
        }
        return out;
      }
      case BuiltinOp::kClip: {
        LVal x = args[0];
        LVal lo, hi;
        bool has_lo = false, has_hi = false;
        if (args.size() > 1 && args[1].kind == LVal::kNum) lo = args[1], has_lo = true;
        if (args.size() > 2 && args[2].kind == LVal::kNum) hi = args[2], has_hi = true;
        if (const Expr* k = kwarg("min"); k && k->kind != ExprKind::kNone) lo = LowerExpr(*k, flow, "bound"), has_lo = true, Refine(lo, "bound");
        if (const Expr* k = kwarg("max"); k && k->kind != ExprKind::kNone) hi = LowerExpr(*k, flow, "bound"), has_hi = true, Refine(hi, "bound");
        if (has_lo) x = Map2(x, lo, [&](V a, V l) { return g_.Op(OpCode::kMaximum, a, l, Const(0), sp); });
        if (has_hi) x = Map2(x, hi, [&](V a, V h) { return g_.Op(OpCode::kMinimum, a, h, Const(0), sp); });
        return x;
      }
      case BuiltinOp::kSum: case BuiltinOp::kPySum: return LVal::Scalar(Sum(Flatten(args[0]), sp));
      case BuiltinOp::kMean: {
        const std::vector<V> xs = Flatten(args[0]);
        return LVal::Scalar(g_.Op(OpCode::kDiv, Sum(xs, sp), Const(static_cast<double>(xs.size())), Const(0), sp));
      }
      case BuiltinOp::kProd: return LVal::Scalar(Fold(OpCode::kMul, Flatten(args[0]), sp));
      case BuiltinOp::kMin:
      case BuiltinOp::kMax: {
        const OpCode code = b.op == BuiltinOp::kMin ? OpCode::kMinimum : OpCode::kMaximum;
        if (b.library == Library::kTorch && args.size() == 2 && !(call.args[2]->type.kind == TypeKind::kInt)) {
          return bin(code);  // torch.max(a, b): elementwise
        }
        const std::vector<V>& xs = args[0].c;
        const V best = Fold(code, xs, sp);
        if (call.type.kind == TypeKind::kTuple) {  // torch.max(x, dim=...): (values, indices)
          V index = Const(0);
          V run = xs[0];
          for (size_t i = 1; i < xs.size(); ++i) {
            // torch: the first extreme value, where NaN is the extreme (its value propagates)
            const V strictly = g_.Op(b.op == BuiltinOp::kMin ? OpCode::kLt : OpCode::kGt, xs[i],
                                     run, Const(0), sp);
            const V first_nan =
                g_.Op(OpCode::kAnd, g_.Op(OpCode::kIsNan, xs[i], Const(0), Const(0), sp),
                      g_.Op(OpCode::kNot, g_.Op(OpCode::kIsNan, run, Const(0), Const(0), sp),
                            Const(0), Const(0), sp),
                      Const(0), sp);
            const V better = g_.Op(OpCode::kOr, strictly, first_nan, Const(0), sp);
            index = g_.Op(OpCode::kSelect, better, Const(static_cast<double>(i)), index, sp);
            run = g_.Op(OpCode::kSelect, better, xs[i], run, sp);
          }
          LVal t;
          t.kind = LVal::kTuple;
          t.elems = {LVal::Scalar(best), LVal::Scalar(index)};
          return t;
        }
        return LVal::Scalar(best);
      }
      case BuiltinOp::kAll: {
        std::vector<V> xs;
        for (const V& v : args[0].c) xs.push_back(Truth(v));
        return LVal::Scalar(Fold(OpCode::kAnd, xs, sp));
      }
      case BuiltinOp::kAny: {
        std::vector<V> xs;
        for (const V& v : args[0].c) xs.push_back(Truth(v));
        return LVal::Scalar(Fold(OpCode::kOr, xs, sp));
      }
      case BuiltinOp::kNorm: {
        double order = 2;
        if (const Expr* k = kwarg("ord")) order = k->type.constant.value_or(2);
        if (const Expr* k = kwarg("p")) order = k->type.constant.value_or(2);
        // the order as a positional: norm(x, ord) or x.norm(p)
        const size_t pos = b.library == Library::kMethod ? 1 : 2;
        if (call.args.size() > pos && call.args[pos]->type.constant) order = *call.args[pos]->type.constant;
        const std::vector<V>& xs = args[0].c;
        std::vector<V> abs;
        for (const V& v : xs) abs.push_back(g_.Op(OpCode::kAbs, v, Const(0), Const(0), sp));
        if (order == 1) return LVal::Scalar(Sum(abs, sp));
        if (std::isinf(order)) return LVal::Scalar(Fold(order > 0 ? OpCode::kMaximum : OpCode::kMinimum, abs, sp));
        return LVal::Scalar(g_.Op(OpCode::kSqrt, Dot(xs, xs, sp), Const(0), Const(0), sp));
      }
      case BuiltinOp::kDot: return LVal::Scalar(Dot(args[0].c, args[1].c, sp));
      case BuiltinOp::kCross: {
        const auto& a = args[0].c;
        const auto& c = args[1].c;
        auto m = [&](V x, V y) { return g_.Op(OpCode::kMul, x, y, Const(0), sp); };
        auto s = [&](V x, V y) { return g_.Op(OpCode::kSub, x, y, Const(0), sp); };
        return LVal::Vec({s(m(a[1], c[2]), m(a[2], c[1])), s(m(a[2], c[0]), m(a[0], c[2])), s(m(a[0], c[1]), m(a[1], c[0]))});
      }
      case BuiltinOp::kArray: {
        if (args[0].kind == LVal::kNum) return args[0].vec ? args[0] : args[0];
        return LVal::Vec(Flatten(args[0]));
      }
      case BuiltinOp::kZeros:
      case BuiltinOp::kOnes:
        return LVal::Vec(std::vector<V>(static_cast<size_t>(call.type.dim), Const(b.op == BuiltinOp::kZeros ? 0 : 1)));
      case BuiltinOp::kZerosLike:
      case BuiltinOp::kOnesLike: {
        LVal out = args[0];
        for (V& v : out.c) v = Const(b.op == BuiltinOp::kZerosLike ? 0 : 1);
        return out;
      }
      case BuiltinOp::kPyMin:
      case BuiltinOp::kPyMax: {
        const OpCode code = b.op == BuiltinOp::kPyMin ? OpCode::kPyMin : OpCode::kPyMax;
        if (args.size() == 1) return LVal::Scalar(Fold(code, args[0].c, sp));
        std::vector<V> xs;
        for (const LVal& a : args) xs.push_back(a.c[0]);
        return LVal::Scalar(Fold(code, xs, sp));
      }
      case BuiltinOp::kLen:
        return LVal::Scalar(Const(call.type.constant.value_or(0)));
      case BuiltinOp::kPi:
      case BuiltinOp::kE:
      case BuiltinOp::kInf:
      case BuiltinOp::kNan:
        break;
    }
    return LVal::Scalar(Const(std::nan("")));
  }

  // the numbers in a vector, or in a list / tuple of scalars
  static std::vector<V> Flatten(const LVal& v) {
    if (v.kind == LVal::kNum) return v.c;
    std::vector<V> out;
    for (const LVal& e : v.elems) {
      for (const V& x : Flatten(e)) out.push_back(x);
    }
    return out;
  }

  LVal CallUser(const Function& fn, const Expr& call, Flow& caller) {
    Flow flow;
    std::vector<bool> have(fn.params.size(), false);
    for (size_t i = 1; i < call.args.size() && i - 1 < fn.params.size(); ++i) {
      flow.env[fn.params[i - 1].name] = LowerExpr(*call.args[i], caller, "constant");
      have[i - 1] = true;
    }
    for (size_t k = 0; k < call.keywords.size(); ++k) {
      for (size_t i = 0; i < fn.params.size(); ++i) {
        if (fn.params[i].name == call.keywords[k]) {
          flow.env[fn.params[i].name] = LowerExpr(*call.kwargs[k], caller, "constant");
          have[i] = true;
        }
      }
    }
    for (size_t i = 0; i < fn.params.size(); ++i) {
      if (!have[i] && fn.params[i].default_value) {
        role_name_ = IsLiteral(*fn.params[i].default_value) ? fn.params[i].name : "";
        flow.env[fn.params[i].name] = LowerExpr(*fn.params[i].default_value, flow, "constant");
        role_name_.clear();
      }
    }
    const Stmt* saved = last_return_;
    last_return_ = nullptr;  // components come from the reward function only
    LowerBlock(fn.body, flow);
    last_return_ = saved;
    return flow.ret_mask ? flow.ret : LVal::None();
  }

  // --- emitting the program ---

  // x * y + z in one pass instead of two (when the product is used only
  // there): one loop over the chunk less, same roundings.
  void FuseMultiplyAdd(const std::vector<bool>& live, V total, const std::vector<std::tuple<std::string, V, bool>>& comps) {
    std::vector<int> uses(g_.varying.size(), 0);
    auto use = [&](const V& v) {
      if (v.kind == V::kVarying) ++uses[v.id];
    };
    for (size_t i = 0; i < g_.varying.size(); ++i) {
      if (!live[i] || g_.varying[i].kind != Node::kOp) continue;
      use(g_.varying[i].a);
      use(g_.varying[i].b);
      use(g_.varying[i].c);
    }
    use(total);
    for (const auto& c : comps) use(std::get<1>(c));
    auto product = [&](const V& v) -> const Node* {
      if (v.kind != V::kVarying || uses[v.id] != 1) return nullptr;
      const Node& n = g_.varying[v.id];
      return n.kind == Node::kOp && n.code == OpCode::kMul ? &n : nullptr;
    };
    for (size_t i = 0; i < g_.varying.size(); ++i) {
      Node& n = g_.varying[i];
      if (!live[i] || n.kind != Node::kOp || (n.code != OpCode::kAdd && n.code != OpCode::kSub)) continue;
      if (const Node* p = product(n.a)) {  // x*y + c, x*y - c
        n.code = n.code == OpCode::kAdd ? OpCode::kMulAdd : OpCode::kMulSub;
        n.c = n.b;
        n.b = p->b;
        n.a = p->a;
      } else if (const Node* q = product(n.b)) {  // c + x*y, c - x*y
        const V c = n.a;
        if (n.code == OpCode::kAdd) {
          n.code = OpCode::kMulAdd;
          n.a = q->a;
          n.b = q->b;
          n.c = c;
        } else {
          n.code = OpCode::kSubMul;
          n.b = q->a;
          n.c = q->b;
        }
      }
    }
  }

  std::unique_ptr<runtime::Program> Emit(Flow& flow) {
    auto prog = std::make_unique<runtime::Program>();
    // outputs
    LVal total = flow.ret;
    std::vector<std::pair<runtime::Output, V>> outputs;
    std::vector<std::tuple<std::string, V, bool>> comps;
    if (total.kind == LVal::kTuple && total.elems.size() == 2 && total.elems[1].kind == LVal::kDict) {
      const LVal& dict = total.elems[1];
      for (size_t i = 0; i < dict.keys.size(); ++i) {
        comps.emplace_back(dict.keys[i], dict.values[i].c.empty() ? Const(0) : dict.values[i].c[0], false);
      }
      total = total.elems[0];
    } else if (last_return_ != nullptr && single_return_ && last_return_->value) {
      const DefinitionOf definition = [&](const Expr& name) -> const Expr* {
        auto it = defs_at_return_.find(name.text);
        return it == defs_at_return_.end() ? nullptr : it->second;
      };
      for (const Term& t : DecomposeSum(*last_return_->value, definition, src_)) {
        auto it = memo_.find(t.expr);
        if (it == memo_.end() || it->second.kind != LVal::kNum || it->second.c.size() != 1) continue;
        comps.emplace_back(t.name, it->second.c[0], t.negated);
      }
      if (comps.size() < 2) comps.clear();  // a single term is the total itself
    }
    const V total_v = total.kind == LVal::kNum && !total.c.empty() ? total.c[0] : Const(std::nan(""));

    // reachability from the outputs
    std::vector<bool> live_u, live_v;
    auto mark_live = [&] {
    live_u.assign(g_.uniform.size(), false);
    live_v.assign(g_.varying.size(), false);
    std::vector<V> stack = {total_v};
    for (const auto& c : comps) stack.push_back(std::get<1>(c));
    while (!stack.empty()) {
      const V v = stack.back();
      stack.pop_back();
      if (v.kind == V::kConst) continue;
      std::vector<bool>& live = v.kind == V::kUniform ? live_u : live_v;
      if (live[v.id]) continue;
      live[v.id] = true;
      const Node& n = v.kind == V::kUniform ? g_.uniform[v.id] : g_.varying[v.id];
      if (n.kind == Node::kOp) {
        stack.push_back(n.a);
        stack.push_back(n.b);
        stack.push_back(n.c);
      }
    }
    };
    mark_live();
    FuseMultiplyAdd(live_v, total_v, comps);
    mark_live();
    // uniform table: parameters, then constants, then computed values
    prog->params = g_.params;
    std::vector<uint32_t> uslot(g_.uniform.size(), 0);
    std::map<uint64_t, uint32_t> const_slot;
    auto push_uniform = [&](double init) {
      prog->uniform_init.push_back(init);
      return static_cast<uint32_t>(prog->uniform_init.size() - 1);
    };
    prog->param_uniform.assign(g_.params.size(), 0);
    for (size_t i = 0; i < g_.uniform.size(); ++i) {
      if (g_.uniform[i].kind == Node::kParam) {
        uslot[i] = push_uniform(g_.params[g_.uniform[i].index].value);
        prog->param_uniform[g_.uniform[i].index] = static_cast<int>(uslot[i]);
      }
    }
    auto constant = [&](double c) {
      const uint64_t bits = std::bit_cast<uint64_t>(c);
      auto it = const_slot.find(bits);
      if (it != const_slot.end()) return it->second;
      const uint32_t s = push_uniform(c);
      const_slot[bits] = s;
      return s;
    };
    // varying schedule: creation order is a topological order
    std::vector<int> last_use(g_.varying.size(), -1);
    std::vector<uint32_t> order;
    for (size_t i = 0; i < g_.varying.size(); ++i) {
      if (live_v[i] && g_.varying[i].kind == Node::kOp) order.push_back(static_cast<uint32_t>(i));
    }
    for (size_t pos = 0; pos < order.size(); ++pos) {
      const Node& n = g_.varying[order[pos]];
      for (const V* v : {&n.a, &n.b, &n.c}) {
        if (v->kind == V::kVarying) last_use[v->id] = static_cast<int>(pos);
      }
    }
    auto mark_output = [&](const V& v) {
      if (v.kind == V::kVarying) last_use[v.id] = static_cast<int>(order.size());  // live to the end
    };
    mark_output(total_v);
    for (const auto& c : comps) mark_output(std::get<1>(c));

    std::vector<uint32_t> reg(g_.varying.size(), 0);
    std::vector<uint32_t> free_regs;
    uint32_t num_regs = 0;
    auto operand = [&](const V& v) -> runtime::Operand {
      if (v.kind == V::kConst) return {runtime::Source::kUniform, constant(v.c)};
      if (v.kind == V::kUniform) return {runtime::Source::kUniform, uslot[v.id]};
      const Node& n = g_.varying[v.id];
      if (n.kind == Node::kObs) return {runtime::Source::kObs, n.index};
      return {runtime::Source::kRegister, reg[v.id]};
    };
    // uniform code (after the constants it uses get slots)
    for (size_t i = 0; i < g_.uniform.size(); ++i) {
      const Node& n = g_.uniform[i];
      if (!live_u[i] || n.kind != Node::kOp) continue;
      runtime::Instr in{n.code, true, 0, operand(n.a), operand(n.b), operand(n.c), n.span.begin, n.span.end};
      uslot[i] = push_uniform(0);
      in.dst = uslot[i];
      prog->uniform_code.push_back(in);
    }
    for (size_t pos = 0; pos < order.size(); ++pos) {
      const uint32_t id = order[pos];
      const Node& n = g_.varying[id];
      runtime::Instr in{n.code, false, 0, operand(n.a), operand(n.b), operand(n.c), n.span.begin, n.span.end};
      uint32_t r;
      if (!free_regs.empty()) {
        r = free_regs.back();
        free_regs.pop_back();
      } else {
        r = num_regs++;
      }
      reg[id] = r;
      in.dst = r;
      prog->varying_code.push_back(in);
      // operands whose last use this was give their registers back (after dst was taken)
      std::vector<uint32_t> released;
      for (const V* v : {&n.a, &n.b, &n.c}) {
        if (v->kind == V::kVarying && g_.varying[v->id].kind == Node::kOp && last_use[v->id] == static_cast<int>(pos)) {
          if (std::find(released.begin(), released.end(), v->id) == released.end()) {
            released.push_back(v->id);
            free_regs.push_back(reg[v->id]);
          }
        }
      }
      if (last_use[id] == -1) free_regs.push_back(r);  // never read (cannot happen for live nodes)
    }
    prog->num_registers = num_regs;
    prog->total = runtime::Output{"total", operand(total_v), false};
    for (const auto& [name, v, neg] : comps) prog->components.push_back(runtime::Output{name, operand(v), neg});
    for (const runtime::ObsField& f : layout_.fields()) {
      for (int k = 0; k < f.dim; ++k) {
        prog->obs_names.push_back(f.dim == 1 ? f.name : fmt::format("{}[{}]", f.name, k));
      }
    }
    prog->Finalize();
    return prog;
  }

 public:
  // The entry's last top-level return: components are read from it.
  void FindLastReturn() {
    if (check_.entry == nullptr) return;
    const Function& fn = *check_.entry;
    int returns = 0;
    std::function<void(const Block&)> count = [&](const Block& b) {
      for (const StmtPtr& s : b) {
        if (s->kind == StmtKind::kReturn) ++returns;
        count(s->body);
        count(s->orelse);
      }
    };
    count(fn.body);
    single_return_ = returns == 1;
    for (const StmtPtr& s : fn.body) {
      if (s->kind == StmtKind::kReturn) last_return_ = s.get();
    }
  }

 private:
  const Module& module_;
  const CheckResult& check_;
  const SourceFile& src_;
  const tasks::TaskSpec& task_;
  const runtime::ObsLayout& layout_;
  Graph g_;
  std::map<std::string, const Function*> functions_;
  std::map<std::string, LVal> module_constants_;
  std::unordered_map<const Expr*, LVal> memo_;
  std::map<std::string, const Expr*> defs_at_return_;
  const Stmt* last_return_ = nullptr;
  bool single_return_ = false;
  std::string role_name_;  // the variable a literal is directly assigned to
};

}  // namespace

runtime::ObsLayout MakeLayout(const tasks::TaskSpec& task) {
  runtime::ObsLayout layout;
  for (const tasks::Observable& o : task.observables) layout.Add(o.name, o.dim);
  // after the observables, so a reward's offsets do not depend on them
  for (const tasks::Observable& o : task.eval_signals) layout.Add(o.name, o.dim);
  return layout;
}

std::unique_ptr<runtime::Program> Lower(const Module& module, const CheckResult& check, const SourceFile& source,
                                        const tasks::TaskSpec& task, const runtime::ObsLayout& layout) {
  assert(check.entry != nullptr && "lowering needs a checked module with an entry function");
  Lowerer lowerer(module, check, source, task, layout);
  lowerer.FindLastReturn();
  return lowerer.Run();
}

std::unique_ptr<runtime::Program> LowerDifference(const Expr& plus, const Expr* minus, const SourceFile& source,
                                                  const tasks::TaskSpec& task, const runtime::ObsLayout& layout) {
  static const Module empty;
  static const CheckResult no_entry;
  Lowerer lowerer(empty, no_entry, source, task, layout);
  return lowerer.RunDifference(plus, minus);
}

Compiled Compile(std::string name, std::string text, const tasks::TaskSpec& task) {
  Compiled c;
  c.front_end = RunFrontEnd(std::move(name), std::move(text), task);
  c.layout = MakeLayout(task);
  if (c.front_end.ok() && c.front_end.check.entry != nullptr) {
    c.program = Lower(c.front_end.module, c.front_end.check, *c.front_end.source, task, c.layout);
  }
  return c;
}

std::string DumpProgram(const runtime::Program& program, const SourceFile& source) {
  // each op's span as line:col and its text (one line, at most 40 characters)
  return program.Dump([&](uint32_t b, uint32_t e) {
    const LineCol pos = source.Position(std::min(b, source.size()));
    std::string text = TermName(source.Text(Span{std::min(b, e), std::min(e, source.size())}));
    return fmt::format("{}:{} {}", pos.line, pos.column, text);
  });
}

std::vector<bool> FieldsRead(const runtime::Program& program, const runtime::ObsLayout& layout) {
  std::vector<bool> read(layout.fields().size(), false);
  auto mark = [&](const runtime::Operand& o) {
    if (o.source != runtime::Source::kObs) return;
    for (size_t f = 0; f < layout.fields().size(); ++f) {
      const runtime::ObsField& field = layout.fields()[f];
      if (static_cast<int>(o.index) >= field.offset &&
          static_cast<int>(o.index) < field.offset + field.dim)
        read[f] = true;
    }
  };
  for (const runtime::Instr& in : program.varying_code) {
    mark(in.a);
    if (runtime::Arity(in.code) >= 2) mark(in.b);
    if (runtime::Arity(in.code) >= 3) mark(in.c);
  }
  mark(program.total.value);
  for (const runtime::Output& o : program.components) mark(o.value);
  return read;
}

}  // namespace rewardc::compiler
