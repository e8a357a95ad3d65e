#include "compiler/lower.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>
#include <tuple>
#include <unordered_map>

#include <fmt/format.h>

#include "compiler/builtins.h"
#include "compiler/components.h"
#include "compiler/emit.h"
#include "compiler/slice.h"
#include "compiler/value_graph.h"
#include "runtime/scalar_ops.h"

namespace rewardc::compiler {
namespace {

using runtime::OpCode;

// A value of the reward language, in graph values: a number or vector (its
// scalars), a tuple, a dict with string keys, or None.
struct LoweredValue {
  enum Kind { kNumber, kTuple, kDict, kNone } kind = kNumber;
  std::vector<Value> scalars;          // kNumber: one for a scalar, one per element for a vector
  bool is_vector = false;              // kNumber: a vector (even of length 1)
  std::vector<LoweredValue> elements;  // kTuple
  std::vector<std::string> keys;       // kDict: the keys, in order
  std::vector<LoweredValue> values;    // kDict: the value of each key
  const Expr* definition = nullptr;    // the expression last assigned (components see through it)

  static LoweredValue None() {
    LoweredValue l;
    l.kind = kNone;
    return l;
  }
  static LoweredValue Scalar(Value v) {
    LoweredValue l;
    l.scalars = {v};
    return l;
  }
  static LoweredValue Vector(std::vector<Value> scalars) {
    LoweredValue l;
    l.scalars = std::move(scalars);
    l.is_vector = true;
    return l;
  }
  bool Same(const LoweredValue& o) const {
    if (kind != o.kind || scalars.size() != o.scalars.size() ||
        elements.size() != o.elements.size() || keys.size() != o.keys.size()) {
      return false;
    }
    for (size_t i = 0; i < scalars.size(); ++i) {
      if (!(scalars[i] == o.scalars[i])) return false;
    }
    for (size_t i = 0; i < elements.size(); ++i) {
      if (!elements[i].Same(o.elements[i])) return false;
    }
    for (size_t i = 0; i < keys.size(); ++i) {
      if (keys[i] != o.keys[i] || !values[i].Same(o.values[i])) return false;
    }
    return true;
  }
};

// The variables in scope, by name.
using Variables = std::map<std::string, LoweredValue>;

// The state of lowering a block: the variables, and which envs have returned.
struct BlockState {
  Variables variables;
  std::optional<Value> returned_mask;  // 1 where the env has returned (none: no env has yet)
  LoweredValue returned;               // the returned value where returned_mask is 1
  bool returned_all = false;           // every path has returned
};

class Lowerer {
 public:
  Lowerer(const Module& module, const CheckResult& check, const SourceFile& src,
          const tasks::TaskSpec& task, const runtime::ObsLayout& layout)
      : module_(module), check_(check), src_(src), task_(task), layout_(layout) {}

  // A standalone value: plus - minus.
  std::unique_ptr<runtime::Program> RunDifference(const Expr& plus, const Expr* minus) {
    BlockState state;
    LoweredValue a = LowerExpr(plus, state, "constant");
    if (minus != nullptr) {
      const LoweredValue b = LowerExpr(*minus, state, "constant");
      a = Map2(a, b, [&](Value x, Value y) {
        return graph_.Op(OpCode::kSub, x, y, Constant(0), plus.span);
      });
    }
    state.returned = a;
    state.returned_mask = Constant(1);
    return Emit(state);
  }

  std::unique_ptr<runtime::Program> Run() {
    for (const auto& fn : module_.functions) functions_[fn->name] = fn.get();
    for (const StmtPtr& s : module_.other) {
      if (s->kind == StmtKind::kAssign && s->targets.size() == 1 &&
          s->targets[0]->kind == ExprKind::kName) {
        role_name_ = IsLiteral(*s->value) ? s->targets[0]->text : "";
        BlockState dummy;
        module_constants_[s->targets[0]->text] = LowerExpr(*s->value, dummy, "constant");
        role_name_.clear();
      }
    }
    const Function& fn = *check_.entry;
    BlockState state;
    for (const Param& p : fn.params) {
      if (const tasks::Observable* o = task_.FindObservable(p.name)) {
        state.variables[p.name] = ObservableValue(*o);
      } else if (const tasks::Constant* c = task_.FindConstant(p.name)) {
        state.variables[p.name] = ConstantValue(*c);
      } else if (task_.IsObservableGroup(p.name)) {  // `states["cubeA_pos"]`
        LoweredValue group;
        group.kind = LoweredValue::kDict;
        for (const tasks::Observable& o : task_.observables) {
          if (o.group != p.name) continue;
          group.keys.push_back(o.name);
          group.values.push_back(ObservableValue(o));
        }
        state.variables[p.name] = std::move(group);
      } else if (p.default_value) {
        role_name_ = IsLiteral(*p.default_value) ? p.name : "";
        state.variables[p.name] = LowerExpr(*p.default_value, state, "constant");
        role_name_.clear();
      }
    }
    LowerBlock(fn.body, state);
    return Emit(state);
  }

 private:
  // --- observables and literals ---

  LoweredValue ObservableValue(const tasks::Observable& o) {
    const int field = *layout_.Find(o.name);
    const runtime::ObsField& f = layout_.fields()[field];
    std::vector<Value> comps;
    for (int k = 0; k < f.dim; ++k)
      comps.push_back(graph_.Observable(static_cast<uint32_t>(f.offset + k)));
    if (o.kind == tasks::ObsKind::kScalar) return LoweredValue::Scalar(comps[0]);
    return LoweredValue::Vector(comps);
  }

  // A task constant ([constants]): a number, truth value (0 or 1), vector,
  // matrix (row-major) or dict of named numbers. A float number and a dict's
  // entries are parameters (tasks::IsTunableConstant); the emitter drops those
  // the outputs do not need.
  LoweredValue ConstantValue(const tasks::Constant& c) {
    std::vector<Value> scalars;
    for (size_t i = 0; i < c.values.size(); ++i) {
      if (!tasks::IsTunableConstant(c)) {
        scalars.push_back(Constant(c.values[i]));
        continue;
      }
      const bool entry = c.kind == tasks::Constant::Kind::kDict && i < c.entry_positions.size();
      scalars.push_back(graph_.TaskConstant(tasks::ConstantParamName(c, i), c.values[i],
                                            entry ? c.entry_positions[i].first : c.line,
                                            entry ? c.entry_positions[i].second : c.column));
    }
    if (c.kind == tasks::Constant::Kind::kVector || c.kind == tasks::Constant::Kind::kMatrix)
      return LoweredValue::Vector(scalars);        // a matrix row-major
    if (c.kind == tasks::Constant::Kind::kDict) {  // `rew_scales["lin_vel"]`
      LoweredValue dict;
      dict.kind = LoweredValue::kDict;
      dict.keys = c.keys;
      for (const Value& v : scalars) dict.values.push_back(LoweredValue::Scalar(v));
      return dict;
    }
    return LoweredValue::Scalar(scalars.empty() ? Constant(std::nan("")) : scalars[0]);
  }

  LoweredValue Lookup(const std::string& name, BlockState& state) {
    if (auto it = state.variables.find(name); it != state.variables.end()) return it->second;
    if (auto it = module_constants_.find(name); it != module_constants_.end()) return it->second;
    if (const tasks::Observable* o = task_.FindObservable(name)) return ObservableValue(*o);
    return LoweredValue::Scalar(Constant(std::nan("")));  // the checker rules this out
  }

  // --- statements ---

  // `1.0` or `-1.0`: the value a named constant is assigned
  static bool IsLiteral(const Expr& e) {
    return e.kind == ExprKind::kNumber ||
           (e.kind == ExprKind::kUnary && e.args[0]->kind == ExprKind::kNumber);
  }

  void LowerBlock(const Block& block, BlockState& state) {
    for (const StmtPtr& s : block) {
      if (state.returned_all) return;
      LowerStmt(*s, state);
    }
  }

  void Bind(const Expr& target, LoweredValue value, const Expr* def, BlockState& state) {
    if (target.kind == ExprKind::kName) {
      value.definition = def;
      state.variables[target.text] = std::move(value);
      return;
    }
    if (target.kind == ExprKind::kSubscript) {  // `v[k] = x`, `v[:, k] = x` (checked)
      LoweredValue& v = state.variables[target.args[0]->text];
      const Expr& index = *target.args.back();
      const long n = static_cast<long>(v.scalars.size());
      long k = static_cast<long>(index.type.constant.value_or(0));
      if (k < 0) k += n;
      v.scalars[std::clamp(k, 0L, n - 1)] = value.scalars[0];
      v.definition = nullptr;  // its components no longer read as its expression
      return;
    }
    if (target.kind == ExprKind::kTuple || target.kind == ExprKind::kList) {
      const bool from_literal =
          def && (def->kind == ExprKind::kTuple || def->kind == ExprKind::kList);
      for (size_t i = 0; i < target.args.size(); ++i) {
        LoweredValue part;
        if (value.kind == LoweredValue::kTuple && i < value.elements.size()) {
          part = value.elements[i];
        } else if (value.kind == LoweredValue::kNumber && i < value.scalars.size()) {
          part = LoweredValue::Scalar(value.scalars[i]);
        }
        Bind(*target.args[i], part,
             from_literal && i < def->args.size() ? def->args[i].get() : nullptr, state);
      }
    }
  }

  void LowerStmt(const Stmt& s, BlockState& state) {
    switch (s.kind) {
      case StmtKind::kAssign: {
        // a literal assigned to a name is a parameter with that name
        if (s.targets.size() == 1 && s.targets[0]->kind == ExprKind::kName && IsLiteral(*s.value)) {
          role_name_ = s.targets[0]->text;
        }
        LoweredValue v = LowerExpr(*s.value, state, "constant");
        role_name_.clear();
        for (const ExprPtr& t : s.targets) Bind(*t, v, s.value.get(), state);
        return;
      }
      case StmtKind::kAnnAssign:
        if (s.value) {
          role_name_ = s.targets[0]->kind == ExprKind::kName && IsLiteral(*s.value)
                           ? s.targets[0]->text
                           : "";
          LoweredValue v = LowerExpr(*s.value, state, "constant");
          role_name_.clear();
          Bind(*s.targets[0], v, s.value.get(), state);
        }
        return;
      case StmtKind::kAugAssign: {
        const LoweredValue lhs = Lookup(s.targets[0]->text, state);
        const LoweredValue rhs = LowerExpr(*s.value, state, RoleFor(s.op));
        Bind(*s.targets[0], Arith(s.op, lhs, rhs, s.span), nullptr, state);
        return;
      }
      case StmtKind::kIf: {
        const Value c = Truth(LowerExpr(*s.value, state, "threshold").scalars[0]);
        BlockState then_flow = state;
        LowerBlock(s.body, then_flow);
        BlockState else_flow = state;
        LowerBlock(s.orelse, else_flow);
        state = MergeBranches(c, std::move(then_flow), std::move(else_flow), s.span);
        return;
      }
      case StmtKind::kFor: {
        std::vector<LoweredValue> items;
        const Expr& iter = *s.value;
        if (iter.kind == ExprKind::kCall && iter.args[0]->kind == ExprKind::kName &&
            iter.args[0]->text == "range") {
          std::vector<double> b;
          // bounds over an outer loop's variable (`range(i)`) differ per iteration: see IndexValue
          for (size_t i = 1; i < iter.args.size(); ++i) {
            b.push_back(
                IndexValue(*iter.args[i], state).value_or(iter.args[i]->type.constant.value_or(0)));
          }
          const double start = b.size() >= 2 ? b[0] : 0, stop = b.size() >= 2 ? b[1] : b[0];
          const double step = b.size() == 3 ? b[2] : 1;
          for (double v = start; step > 0 ? v < stop : v > stop; v += step)
            items.push_back(LoweredValue::Scalar(Constant(v)));
        } else {
          const LoweredValue seq = LowerExpr(iter, state, "constant");
          if (seq.kind == LoweredValue::kTuple) items = seq.elements;
          for (const Value& v : seq.scalars) items.push_back(LoweredValue::Scalar(v));
        }
        for (LoweredValue& item : items) {
          if (state.returned_all) break;
          Bind(*s.targets[0], item, nullptr, state);
          LowerBlock(s.body, state);
        }
        return;
      }
      case StmtKind::kReturn: {
        LoweredValue v = s.value ? LowerExpr(*s.value, state, "constant") : LoweredValue::None();
        if (!state.returned_mask) {
          state.returned = std::move(v);
        } else {
          state.returned = SelectValue(*state.returned_mask, state.returned, v, s.span);
        }
        state.returned_mask = Constant(1);
        state.returned_all = true;
        if (&s == last_return_) {
          defs_at_return_.clear();
          for (const auto& [name, val] : state.variables) defs_at_return_[name] = val.definition;
        }
        return;
      }
      default: return;  // pass, docstrings, bare expressions: no effect on the reward
    }
  }

  BlockState MergeBranches(Value c, BlockState t, BlockState e, Span span) {
    BlockState out;
    if (t.returned_all && e.returned_all) {
      out.returned_all = true;
    } else if (t.returned_all) {
      out.variables = e.variables;
    } else if (e.returned_all) {
      out.variables = t.variables;
    } else {
      out.variables = t.variables;
      for (auto& [name, ev] : e.variables) {
        auto it = out.variables.find(name);
        if (it == out.variables.end()) {
          out.variables[name] = ev;
        } else if (!it->second.Same(ev)) {
          LoweredValue merged = SelectValue(c, it->second, ev, span);
          merged.definition = nullptr;  // two definitions reach here
          it->second = merged;
        }
      }
    }
    if (t.returned_mask || e.returned_mask) {
      const Value tm = t.returned_mask ? *t.returned_mask : Constant(0);
      const Value em = e.returned_mask ? *e.returned_mask : Constant(0);
      out.returned_mask = graph_.Op(OpCode::kSelect, c, tm, em, span);
      const LoweredValue& tr = t.returned_mask ? t.returned : e.returned;
      const LoweredValue& er = e.returned_mask ? e.returned : t.returned;
      out.returned = SelectValue(c, tr, er, span);
    }
    return out;
  }

  // c ? a : b, component by component (scalars broadcast)
  LoweredValue SelectValue(Value c, const LoweredValue& a, const LoweredValue& b, Span span) {
    if (a.kind == LoweredValue::kTuple && b.kind == LoweredValue::kTuple) {
      LoweredValue out;
      out.kind = LoweredValue::kTuple;
      for (size_t i = 0; i < a.elements.size() && i < b.elements.size(); ++i)
        out.elements.push_back(SelectValue(c, a.elements[i], b.elements[i], span));
      return out;
    }
    if (a.kind == LoweredValue::kDict || b.kind == LoweredValue::kDict) {
      LoweredValue out;
      out.kind = LoweredValue::kDict;
      auto find = [](const LoweredValue& d, const std::string& k) -> const LoweredValue* {
        for (size_t i = 0; i < d.keys.size(); ++i) {
          if (d.keys[i] == k) return &d.values[i];
        }
        return nullptr;
      };
      const LoweredValue zero = LoweredValue::Scalar(Constant(0));
      for (size_t i = 0; i < a.keys.size(); ++i) {
        const LoweredValue* bv = find(b, a.keys[i]);
        out.keys.push_back(a.keys[i]);
        out.values.push_back(SelectValue(c, a.values[i], bv ? *bv : zero, span));
      }
      for (size_t i = 0; i < b.keys.size(); ++i) {
        if (find(a, b.keys[i])) continue;
        out.keys.push_back(b.keys[i]);
        out.values.push_back(SelectValue(c, zero, b.values[i], span));
      }
      return out;
    }
    if (a.kind != LoweredValue::kNumber || b.kind != LoweredValue::kNumber)
      return a.kind == LoweredValue::kNone ? b : a;
    return Map2(a, b, [&](Value x, Value y) { return graph_.Op(OpCode::kSelect, c, x, y, span); });
  }

  template <class F>
  LoweredValue Map2(const LoweredValue& a, const LoweredValue& b, F f) {
    const size_t n = std::max(a.scalars.size(), b.scalars.size());
    std::vector<Value> out;
    out.reserve(n);
    for (size_t i = 0; i < n; ++i)
      // a scalar or vec1 broadcasts; a matrix's rows combine with a vector of their length
      out.push_back(f(a.scalars[i % a.scalars.size()], b.scalars[i % b.scalars.size()]));
    LoweredValue l;
    l.scalars = std::move(out);
    l.is_vector = a.is_vector || b.is_vector;
    return l;
  }
  template <class F>
  LoweredValue Map1(const LoweredValue& a, F f) {
    LoweredValue l;
    for (const Value& v : a.scalars) l.scalars.push_back(f(v));
    l.is_vector = a.is_vector;
    return l;
  }

  Value Truth(Value v) { return graph_.Op(OpCode::kTruth, v); }

  static const char* RoleFor(Op op) {
    switch (op) {
      case Op::kMul:
      case Op::kDiv: return "weight";
      case Op::kAdd:
      case Op::kSub: return "offset";
      case Op::kPow: return "exponent";
      default: return "constant";
    }
  }

  LoweredValue Arith(Op op, const LoweredValue& a, const LoweredValue& b, Span span) {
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
      case Op::kMatMul: return LoweredValue::Scalar(Dot(a.scalars, b.scalars, span));
      default: code = OpCode::kAdd; break;
    }
    return Map2(a, b, [&](Value x, Value y) { return graph_.Op(code, x, y, Constant(0), span); });
  }

  // numpy's summation order: sequential below 8 terms, else eight running sums
  // combined pairwise (numpy's pairwise_sum for blocks up to 128).
  // True when v can never be -0 (a sum starting with it is never -0).
  bool NeverNegativeZero(Value v) const {
    if (v.kind == Value::kConstant) return !std::signbit(v.constant);
    const Node& n = v.kind == Value::kUniform ? graph_.uniform[v.id] : graph_.varying[v.id];
    if (n.kind != Node::kOp) return false;
    switch (n.code) {
      case OpCode::kAbs:
      case OpCode::kSquare:
      case OpCode::kExp:
      case OpCode::kLt:
      case OpCode::kLe:
      case OpCode::kGt:
      case OpCode::kGe:
      case OpCode::kEq:
      case OpCode::kNe:
      case OpCode::kAnd:
      case OpCode::kOr:
      case OpCode::kXor:
      case OpCode::kNot:
      case OpCode::kTruth: return true;
      case OpCode::kMul: return n.a == n.b;  // x * x
      default: return false;
    }
  }

  // numpy's sums (np.sum, np.mean, np.dot through BLAS) and Python's sum()
  // start from +0, so a sum of negative zeros is +0 where adding the terms
  // alone gives -0 (and 1 / sum would be -inf instead of inf). One add of 0
  // restores the sign; it is left out when the first term is never -0.
  Value Sum(const std::vector<Value>& xs, Span span) {
    if (xs.empty()) return Constant(0);
    const Value s = SumTerms(xs, span);
    return NeverNegativeZero(xs[0]) ? s
                                    : graph_.Op(OpCode::kAdd, Constant(0), s, Constant(0), span);
  }

  Value SumTerms(const std::vector<Value>& xs, Span span) {
    if (xs.size() < 8) {
      Value acc = xs[0];
      for (size_t i = 1; i < xs.size(); ++i)
        acc = graph_.Op(OpCode::kAdd, acc, xs[i], Constant(0), span);
      return acc;
    }
    Value r[8];
    for (int k = 0; k < 8; ++k) r[k] = xs[k];
    size_t i = 8;
    for (; i + 8 <= xs.size(); i += 8) {
      for (int k = 0; k < 8; ++k)
        r[k] = graph_.Op(OpCode::kAdd, r[k], xs[i + k], Constant(0), span);
    }
    auto add = [&](Value x, Value y) { return graph_.Op(OpCode::kAdd, x, y, Constant(0), span); };
    Value res = add(add(add(r[0], r[1]), add(r[2], r[3])), add(add(r[4], r[5]), add(r[6], r[7])));
    for (; i < xs.size(); ++i) res = add(res, xs[i]);
    return res;
  }
  Value Dot(const std::vector<Value>& a, const std::vector<Value>& b, Span span) {
    std::vector<Value> prods;
    for (size_t i = 0; i < a.size() && i < b.size(); ++i)
      prods.push_back(graph_.Op(OpCode::kMul, a[i], b[i], Constant(0), span));
    return Sum(prods, span);
  }
  Value Fold(OpCode code, const std::vector<Value>& xs, Span span) {
    Value acc = xs.empty() ? Constant(0) : xs[0];
    for (size_t i = 1; i < xs.size(); ++i) acc = graph_.Op(code, acc, xs[i], Constant(0), span);
    return acc;
  }

  // --- expressions ---

  // `role` says what a literal directly below would be (weight, threshold, ...).
  LoweredValue LowerExpr(const Expr& e, BlockState& state, const char* role) {
    LoweredValue v = LowerInner(e, state, role);
    lowered_[&e] = v;
    return v;
  }

  // A literal (or a variable holding one) that only now shows its role: keep the
  // most informative role.
  void Refine(const LoweredValue& v, const char* role) {
    if (v.kind != LoweredValue::kNumber || v.scalars.size() != 1) return;
    if (runtime::Param* p = graph_.AsParam(v.scalars[0])) {
      if (p->role == "constant") p->role = role;
    }
  }

  LoweredValue LowerInner(const Expr& e, BlockState& state, const char* role) {
    switch (e.kind) {
      case ExprKind::kNumber: {
        std::string r = role;
        if (r == "offset" && e.number > 0 && e.number < 1e-3) r = "epsilon";
        return LoweredValue::Scalar(graph_.Param(e, src_, role_name_, r));
      }
      case ExprKind::kBool: return LoweredValue::Scalar(Constant(e.number));
      case ExprKind::kNone: return LoweredValue::None();
      case ExprKind::kString: return LoweredValue::None();
      case ExprKind::kName:
        // a builtin constant imported by name (`from math import pi`): the
        // checker's value; every other name is a variable, constant or observable
        if (e.type.constant && !state.variables.count(e.text) && !module_constants_.count(e.text) &&
            task_.FindObservable(e.text) == nullptr) {
          return LoweredValue::Scalar(Constant(*e.type.constant));
        }
        return Lookup(e.text, state);
      case ExprKind::kAttribute: {
        // np.pi, math.e: the checker's value. Only for modules: the constant
        // facts of a value (`(x - x).T` is 0 by W0201) hold for finite inputs
        // only, so `.T` and `.real` lower their base.
        if (e.type.constant && e.args[0]->type.kind == TypeKind::kModule) {
          return LoweredValue::Scalar(Constant(*e.type.constant));
        }
        if (e.args[0]->kind == ExprKind::kName && e.args[0]->text == "self") {
          // accepted only as an observable (the checker reported it)
          if (const tasks::Observable* o = task_.FindObservable(e.text)) return ObservableValue(*o);
        }
        return LowerExpr(*e.args[0], state, role);  // x.T, x.real
      }
      case ExprKind::kUnary: {
        const LoweredValue a = LowerExpr(*e.args[0], state, role);
        if (e.op == Op::kPos) return a;
        if (e.op == Op::kInvert)
          return Map1(a, [&](Value x) {
            return graph_.Op(OpCode::kNot, x, Constant(0), Constant(0), e.span);
          });
        return Map1(a, [&](Value x) {
          return graph_.Op(OpCode::kNeg, x, Constant(0), Constant(0), e.span);
        });
      }
      case ExprKind::kBinary: {
        const char* r = RoleFor(e.op);
        const LoweredValue a = LowerExpr(*e.args[0], state, e.op == Op::kPow ? "constant" : r);
        const LoweredValue b = LowerExpr(*e.args[1], state, r);
        Refine(a, e.op == Op::kPow ? "constant" : r);
        Refine(b, r);
        return Arith(e.op, a, b, e.span);
      }
      case ExprKind::kCompare: {
        std::vector<LoweredValue> vals;
        for (const ExprPtr& a : e.args) {
          vals.push_back(LowerExpr(*a, state, "threshold"));
          Refine(vals.back(), "threshold");
        }
        LoweredValue acc;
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
          LoweredValue pair = Map2(vals[i], vals[i + 1], [&](Value x, Value y) {
            return graph_.Op(code, x, y, Constant(0), e.span);
          });
          acc = i == 0 ? pair : Map2(acc, pair, [&](Value x, Value y) {
            return graph_.Op(OpCode::kAnd, x, y, Constant(0), e.span);
          });
        }
        return acc;
      }
      case ExprKind::kAnd:
      case ExprKind::kOr: {
        bool all_bool = true;
        for (const ExprPtr& a : e.args) all_bool = all_bool && a->type.kind == TypeKind::kBool;
        Value acc = LowerExpr(*e.args[0], state, "threshold").scalars[0];
        for (size_t i = 1; i < e.args.size(); ++i) {
          const Value x = LowerExpr(*e.args[i], state, "threshold").scalars[0];
          if (all_bool) {
            acc = graph_.Op(e.kind == ExprKind::kAnd ? OpCode::kAnd : OpCode::kOr, acc, x,
                            Constant(0), e.span);
          } else if (e.kind == ExprKind::kAnd) {  // Python: a and b is a if a is false, else b
            acc = graph_.Op(OpCode::kSelect, acc, x, acc, e.span);
          } else {  // a or b is a if a is true, else b
            acc = graph_.Op(OpCode::kSelect, acc, acc, x, e.span);
          }
        }
        return LoweredValue::Scalar(acc);
      }
      case ExprKind::kNot:
        return LoweredValue::Scalar(graph_.Op(OpCode::kNot,
                                              LowerExpr(*e.args[0], state, "threshold").scalars[0],
                                              Constant(0), Constant(0), e.span));
      case ExprKind::kIfExp: {
        const Value c = LowerExpr(*e.args[0], state, "threshold").scalars[0];
        const LoweredValue a = LowerExpr(*e.args[1], state, "constant");
        const LoweredValue b = LowerExpr(*e.args[2], state, "constant");
        return SelectValue(c, a, b, e.span);
      }
      case ExprKind::kTuple:
      case ExprKind::kList: {
        LoweredValue t;
        t.kind = LoweredValue::kTuple;
        for (const ExprPtr& a : e.args) t.elements.push_back(LowerExpr(*a, state, role));
        return t;
      }
      case ExprKind::kDict: {
        LoweredValue d;
        d.kind = LoweredValue::kDict;
        for (size_t i = 0; i + 1 < e.args.size(); i += 2) {
          LoweredValue value = LowerExpr(*e.args[i + 1], state, "constant");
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
      case ExprKind::kSubscript: return LowerSubscript(e, state);
      case ExprKind::kCall: return LowerCall(e, state);
      default: return LoweredValue::Scalar(Constant(std::nan("")));  // rejected by the checker
    }
  }

  // The value of a constant index or slice bound. The checker annotates an
  // expression once, so over a loop variable its annotation holds a single
  // iteration's value; names are read from the state (the iteration being
  // unrolled) instead. Literals are not lowered here: they are no parameters.
  std::optional<double> IndexValue(const Expr& x, BlockState& state) {
    switch (x.kind) {
      case ExprKind::kNumber: return x.number;
      case ExprKind::kName: {
        const LoweredValue v = Lookup(x.text, state);
        if (v.kind == LoweredValue::kNumber && v.scalars.size() == 1 &&
            v.scalars[0].kind == Value::kConstant)
          return v.scalars[0].constant;
        break;
      }
      case ExprKind::kUnary: {
        const std::optional<double> a = IndexValue(*x.args[0], state);
        if (a && x.op == Op::kNeg) return -*a;
        if (a && x.op == Op::kPos) return a;
        break;
      }
      case ExprKind::kBinary: {
        const std::optional<double> a = IndexValue(*x.args[0], state),
                                    b = IndexValue(*x.args[1], state);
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

  LoweredValue LowerSubscript(const Expr& e, BlockState& state) {
    const LoweredValue base = LowerExpr(*e.args[0], state, "constant");
    if (!e.gather.empty()) {  // a matrix's rows and columns, an index list (checked)
      std::vector<Value> out;
      for (int k : e.gather) out.push_back(base.scalars[static_cast<size_t>(k)]);
      if (e.type.kind != TypeKind::kVec && e.type.kind != TypeKind::kMat)
        return LoweredValue::Scalar(out[0]);
      return LoweredValue::Vector(out);
    }
    std::vector<const Expr*> idx;
    for (size_t i = 1; i < e.args.size(); ++i) idx.push_back(e.args[i].get());
    while (idx.size() > 1 && (idx[0]->kind == ExprKind::kEllipsis ||
                              (idx[0]->kind == ExprKind::kSlice && !idx[0]->args[0] &&
                               !idx[0]->args[1] && !idx[0]->args[2]))) {
      idx.erase(idx.begin());
    }
    const Expr& index = *idx[0];
    if (base.kind == LoweredValue::kDict) {  // a group or dict constant: the key (checked)
      for (size_t i = 0; i < base.keys.size(); ++i) {
        if (base.keys[i] == index.text) return base.values[i];
      }
      return LoweredValue::Scalar(Constant(std::nan("")));
    }
    if (base.kind == LoweredValue::kTuple) {
      long k = ToLong(IndexValue(index, state));
      if (k < 0) k += static_cast<long>(base.elements.size());
      return base.elements[k];
    }
    const long n = static_cast<long>(base.scalars.size());
    if (index.kind == ExprKind::kNone)  // `s[:, None]` (checked): a vec1
      return LoweredValue::Vector(base.scalars);
    if (index.kind == ExprKind::kEllipsis) return base;
    if (index.kind == ExprKind::kSlice) {
      if (!base.is_vector) return base;  // x[:] of a scalar
      long b[3] = {0, n, 1};
      bool given[3] = {false, false, false};
      for (int i = 0; i < 3; ++i) {
        if (index.args[i]) {
          b[i] = ToLong(IndexValue(*index.args[i], state));
          given[i] = true;
        }
      }
      const long step = b[2];
      std::vector<Value> out;
      for (long k : SliceIndices(n, given[0] ? std::optional<long>(b[0]) : std::nullopt,
                                 given[1] ? std::optional<long>(b[1]) : std::nullopt, step)) {
        out.push_back(base.scalars[k]);
      }
      return LoweredValue::Vector(out);
    }
    long k = ToLong(IndexValue(index, state));
    if (k < 0) k += n;
    return LoweredValue::Scalar(base.scalars[std::clamp(k, 0L, n - 1)]);
  }

  LoweredValue LowerCall(const Expr& call, BlockState& state) {
    const Expr& callee = *call.args[0];
    if (callee.type.kind == TypeKind::kFunction)
      return CallUser(*callee.type.function, call, state);
    const Builtin& b = *callee.type.builtin;
    std::vector<LoweredValue> args;
    if (b.library == Library::kMethod)
      args.push_back(LowerExpr(*callee.args[0], state, "constant"));
    const char* role = (b.rule == ShapeRule::kElementwise3 || b.rule == ShapeRule::kVariadicMinMax)
                           ? "bound"
                           : "constant";
    for (size_t i = 1; i < call.args.size(); ++i) {
      args.push_back(LowerExpr(*call.args[i], state, role));
      Refine(args.back(), role);
    }
    if (b.rule == ShapeRule::kReduce && !call.gather.empty())
      return ReduceGroups(b, call, std::move(args), state);
    if (b.rule == ShapeRule::kStack) {  // the elements' components, in the checker's order
      const std::vector<Value> all = Flatten(args[0]);
      std::vector<Value> out;
      for (int k : call.gather) out.push_back(all[static_cast<size_t>(k)]);
      return LoweredValue::Vector(out);
    }
    return LowerBuiltin(b, call, std::move(args), state);
  }

  // A reduction along one axis of a matrix: the checker's call.gather lists the
  // operand's components group by group; each group reduces to one component.
  LoweredValue ReduceGroups(const Builtin& b, const Expr& call, std::vector<LoweredValue> args,
                            BlockState& state) {
    const Type& t = call.type.kind == TypeKind::kTuple ? call.type.elems[0] : call.type;
    const size_t groups = static_cast<size_t>(std::max(t.dim, 1));
    const size_t size = call.gather.size() / groups;
    const LoweredValue x = args[0];
    std::vector<LoweredValue> parts;
    for (size_t g = 0; g < groups; ++g) {
      std::vector<Value> group;
      for (size_t k = 0; k < size; ++k)
        group.push_back(x.scalars[static_cast<size_t>(call.gather[g * size + k])]);
      args[0] = LoweredValue::Vector(group);
      parts.push_back(LowerBuiltin(b, call, args, state));
    }
    auto column = [&](size_t element) {  // the g-th result's scalar, or its tuple's element
      std::vector<Value> out;
      for (const LoweredValue& p : parts)
        out.push_back(p.kind == LoweredValue::kTuple ? p.elements[element].scalars[0]
                                                     : p.scalars[0]);
      return LoweredValue::Vector(out);
    };
    if (call.type.kind != TypeKind::kTuple) return column(0);
    LoweredValue pair;  // torch.max(m, dim=...): (values, indices)
    pair.kind = LoweredValue::kTuple;
    pair.elements = {column(0), column(1)};
    return pair;
  }

  LoweredValue LowerBuiltin(const Builtin& b, const Expr& call, std::vector<LoweredValue> args,
                            BlockState& state) {
    auto kwarg = [&](const char* name) -> const Expr* {
      for (size_t k = 0; k < call.keywords.size(); ++k) {
        if (call.keywords[k] == name) return call.kwargs[k].get();
      }
      return nullptr;
    };
    const Span sp = call.span;
    auto un = [&](OpCode code) {
      return Map1(args[0],
                  [&](Value x) { return graph_.Op(code, x, Constant(0), Constant(0), sp); });
    };
    auto bin = [&](OpCode code) {
      return Map2(args[0], args[1],
                  [&](Value x, Value y) { return graph_.Op(code, x, y, Constant(0), sp); });
    };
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
        if (call.type.constant && args[0].kind != LoweredValue::kNumber)
          return LoweredValue::Scalar(Constant(*call.type.constant));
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
        LoweredValue out = args[0];
        const std::vector<Value>& fill = args[1].scalars;
        for (size_t i = 0; i < out.scalars.size(); ++i)
          out.scalars[i] = fill[fill.size() == 1 ? 0 : i];
        return out;
      }
      case BuiltinOp::kWhere: {
        const LoweredValue& c = args[0];
        const LoweredValue ab =
            Map2(args[1], args[2], [](Value x, Value) { return x; });  // broadcast shape of a, b
        const size_t n = std::max(c.scalars.size(), ab.scalars.size());
        LoweredValue out;
        out.is_vector = c.is_vector || args[1].is_vector || args[2].is_vector;
        for (size_t i = 0; i < n; ++i) {
          auto at = [&](const LoweredValue& l) { return l.scalars[i % l.scalars.size()]; };
          out.scalars.push_back(graph_.Op(OpCode::kSelect, at(c), at(args[1]), at(args[2]), sp));
        }
        return out;
      }
      case BuiltinOp::kClip: {
        LoweredValue x = args[0];
        LoweredValue lo, hi;
        bool has_lo = false, has_hi = false;
        if (args.size() > 1 && args[1].kind == LoweredValue::kNumber) lo = args[1], has_lo = true;
        if (args.size() > 2 && args[2].kind == LoweredValue::kNumber) hi = args[2], has_hi = true;
        if (const Expr* k = kwarg("min"); k && k->kind != ExprKind::kNone)
          lo = LowerExpr(*k, state, "bound"), has_lo = true, Refine(lo, "bound");
        if (const Expr* k = kwarg("max"); k && k->kind != ExprKind::kNone)
          hi = LowerExpr(*k, state, "bound"), has_hi = true, Refine(hi, "bound");
        if (has_lo)
          x = Map2(x, lo, [&](Value a, Value l) {
            return graph_.Op(OpCode::kMaximum, a, l, Constant(0), sp);
          });
        if (has_hi)
          x = Map2(x, hi, [&](Value a, Value h) {
            return graph_.Op(OpCode::kMinimum, a, h, Constant(0), sp);
          });
        return x;
      }
      case BuiltinOp::kSum:
      case BuiltinOp::kPySum: return LoweredValue::Scalar(Sum(Flatten(args[0]), sp));
      case BuiltinOp::kMean: {
        const std::vector<Value> xs = Flatten(args[0]);
        return LoweredValue::Scalar(graph_.Op(
            OpCode::kDiv, Sum(xs, sp), Constant(static_cast<double>(xs.size())), Constant(0), sp));
      }
      case BuiltinOp::kProd: return LoweredValue::Scalar(Fold(OpCode::kMul, Flatten(args[0]), sp));
      case BuiltinOp::kMin:
      case BuiltinOp::kMax: {
        const OpCode code = b.op == BuiltinOp::kMin ? OpCode::kMinimum : OpCode::kMaximum;
        if (b.library == Library::kTorch && args.size() == 2 &&
            !(call.args[2]->type.kind == TypeKind::kInt)) {
          return bin(code);  // torch.max(a, b): elementwise
        }
        const std::vector<Value>& xs = args[0].scalars;
        const Value best = Fold(code, xs, sp);
        if (call.type.kind == TypeKind::kTuple) {  // torch.max(x, dim=...): (values, indices)
          Value index = Constant(0);
          Value run = xs[0];
          for (size_t i = 1; i < xs.size(); ++i) {
            // torch: the first extreme value, where NaN is the extreme (its value propagates)
            const Value strictly = graph_.Op(b.op == BuiltinOp::kMin ? OpCode::kLt : OpCode::kGt,
                                             xs[i], run, Constant(0), sp);
            const Value first_nan = graph_.Op(
                OpCode::kAnd, graph_.Op(OpCode::kIsNan, xs[i], Constant(0), Constant(0), sp),
                graph_.Op(OpCode::kNot,
                          graph_.Op(OpCode::kIsNan, run, Constant(0), Constant(0), sp), Constant(0),
                          Constant(0), sp),
                Constant(0), sp);
            const Value better = graph_.Op(OpCode::kOr, strictly, first_nan, Constant(0), sp);
            index = graph_.Op(OpCode::kSelect, better, Constant(static_cast<double>(i)), index, sp);
            run = graph_.Op(OpCode::kSelect, better, xs[i], run, sp);
          }
          LoweredValue t;
          t.kind = LoweredValue::kTuple;
          t.elements = {LoweredValue::Scalar(best), LoweredValue::Scalar(index)};
          return t;
        }
        return LoweredValue::Scalar(best);
      }
      case BuiltinOp::kAll: {
        std::vector<Value> xs;
        for (const Value& v : args[0].scalars) xs.push_back(Truth(v));
        return LoweredValue::Scalar(Fold(OpCode::kAnd, xs, sp));
      }
      case BuiltinOp::kAny: {
        std::vector<Value> xs;
        for (const Value& v : args[0].scalars) xs.push_back(Truth(v));
        return LoweredValue::Scalar(Fold(OpCode::kOr, xs, sp));
      }
      case BuiltinOp::kNorm: {
        double order = 2;
        if (const Expr* k = kwarg("ord")) order = k->type.constant.value_or(2);
        if (const Expr* k = kwarg("p")) order = k->type.constant.value_or(2);
        // the order as a positional: norm(x, ord) or x.norm(p)
        const size_t pos = b.library == Library::kMethod ? 1 : 2;
        if (call.args.size() > pos && call.args[pos]->type.constant)
          order = *call.args[pos]->type.constant;
        const std::vector<Value>& xs = args[0].scalars;
        std::vector<Value> abs;
        for (const Value& v : xs)
          abs.push_back(graph_.Op(OpCode::kAbs, v, Constant(0), Constant(0), sp));
        if (order == 1) return LoweredValue::Scalar(Sum(abs, sp));
        if (std::isinf(order))
          return LoweredValue::Scalar(
              Fold(order > 0 ? OpCode::kMaximum : OpCode::kMinimum, abs, sp));
        return LoweredValue::Scalar(
            graph_.Op(OpCode::kSqrt, Dot(xs, xs, sp), Constant(0), Constant(0), sp));
      }
      case BuiltinOp::kDot: return LoweredValue::Scalar(Dot(args[0].scalars, args[1].scalars, sp));
      case BuiltinOp::kCross: {
        const auto& a = args[0].scalars;
        const auto& c = args[1].scalars;
        auto m = [&](Value x, Value y) { return graph_.Op(OpCode::kMul, x, y, Constant(0), sp); };
        auto s = [&](Value x, Value y) { return graph_.Op(OpCode::kSub, x, y, Constant(0), sp); };
        return LoweredValue::Vector({s(m(a[1], c[2]), m(a[2], c[1])),
                                     s(m(a[2], c[0]), m(a[0], c[2])),
                                     s(m(a[0], c[1]), m(a[1], c[0]))});
      }
      case BuiltinOp::kArray: {
        if (args[0].kind == LoweredValue::kNumber) return args[0].is_vector ? args[0] : args[0];
        return LoweredValue::Vector(Flatten(args[0]));
      }
      case BuiltinOp::kZeros:
      case BuiltinOp::kOnes:
        return LoweredValue::Vector(std::vector<Value>(
            static_cast<size_t>(call.type.dim), Constant(b.op == BuiltinOp::kZeros ? 0 : 1)));
      case BuiltinOp::kZerosLike:
      case BuiltinOp::kOnesLike: {
        LoweredValue out = args[0];
        for (Value& v : out.scalars) v = Constant(b.op == BuiltinOp::kZerosLike ? 0 : 1);
        return out;
      }
      case BuiltinOp::kPyMin:
      case BuiltinOp::kPyMax: {
        const OpCode code = b.op == BuiltinOp::kPyMin ? OpCode::kPyMin : OpCode::kPyMax;
        if (args.size() == 1) return LoweredValue::Scalar(Fold(code, args[0].scalars, sp));
        std::vector<Value> xs;
        for (const LoweredValue& a : args) xs.push_back(a.scalars[0]);
        return LoweredValue::Scalar(Fold(code, xs, sp));
      }
      case BuiltinOp::kLen: return LoweredValue::Scalar(Constant(call.type.constant.value_or(0)));
      case BuiltinOp::kStack:
      case BuiltinOp::kCat: break;  // LowerCall joins them
      case BuiltinOp::kUnsqueeze:
      case BuiltinOp::kSqueeze:  // the checker decided the shape: a scalar, a vec1, or as it was
        if (call.type.kind == TypeKind::kMat) return LoweredValue::Vector(args[0].scalars);
        if (call.type.kind == TypeKind::kVec && !args[0].is_vector)
          return LoweredValue::Vector({args[0].scalars[0]});
        if (call.type.kind != TypeKind::kVec && args[0].is_vector)
          return LoweredValue::Scalar(args[0].scalars[0]);
        return args[0];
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
      case BuiltinOp::kQuatFromAngleAxis: return LowerIsaacGym(b, call, args, kwarg, state);
      case BuiltinOp::kPi:
      case BuiltinOp::kE:
      case BuiltinOp::kInf:
      case BuiltinOp::kNan: break;
    }
    return LoweredValue::Scalar(Constant(std::nan("")));
  }

  // Isaac Gym's helpers, per env, with upstream's operations in upstream's order
  // (isaacgym/torch_utils.py): a quaternion's x, y, z, w are read and written in the
  // task's quaternion order.
  template <typename Kwarg>
  LoweredValue LowerIsaacGym(const Builtin& b, const Expr& call,
                             const std::vector<LoweredValue>& args, const Kwarg& kwarg,
                             BlockState& state) {
    const Span sp = call.span;
    const bool xyzw = task_.quaternion_order == tasks::QuatOrder::kXyzw;
    auto op2 = [&](OpCode code, Value x, Value y) {
      return graph_.Op(code, x, y, Constant(0), sp);
    };
    auto add = [&](Value x, Value y) { return op2(OpCode::kAdd, x, y); };
    auto sub = [&](Value x, Value y) { return op2(OpCode::kSub, x, y); };
    auto mul = [&](Value x, Value y) { return op2(OpCode::kMul, x, y); };
    auto div = [&](Value x, Value y) { return op2(OpCode::kDiv, x, y); };
    auto op1 = [&](OpCode code, Value x) { return op2(code, x, Constant(0)); };
    auto c = [&](double v) { return Constant(v); };
    struct Quat {
      Value x, y, z, w;
    };
    auto parts = [&](const LoweredValue& q) {
      const auto& s = q.scalars;
      return xyzw ? Quat{s[0], s[1], s[2], s[3]} : Quat{s[1], s[2], s[3], s[0]};
    };
    auto quat = [&](Quat q) {
      return LoweredValue::Vector(xyzw ? std::vector<Value>{q.x, q.y, q.z, q.w}
                                       : std::vector<Value>{q.w, q.x, q.y, q.z});
    };
    using V3 = std::array<Value, 3>;
    auto v3 = [](const LoweredValue& v) { return V3{v.scalars[0], v.scalars[1], v.scalars[2]}; };
    auto cross = [&](const V3& a, const V3& d) {
      return V3{sub(mul(a[1], d[2]), mul(a[2], d[1])), sub(mul(a[2], d[0]), mul(a[0], d[2])),
                sub(mul(a[0], d[1]), mul(a[1], d[0]))};
    };
    auto vector = [](const V3& v) { return LoweredValue::Vector({v[0], v[1], v[2]}); };
    auto quat_mul = [&](Quat a, Quat d) {
      const Value ww = mul(add(a.z, a.x), add(d.x, d.y));
      const Value yy = mul(sub(a.w, a.y), add(d.w, d.z));
      const Value zz = mul(add(a.w, a.y), sub(d.w, d.z));
      const Value xx = add(add(ww, yy), zz);
      const Value qq = mul(c(0.5), add(xx, mul(sub(a.z, a.x), sub(d.x, d.y))));
      return Quat{add(sub(qq, xx), mul(add(a.x, a.w), add(d.x, d.w))),
                  add(sub(qq, yy), mul(sub(a.w, a.x), add(d.y, d.z))),
                  add(sub(qq, zz), mul(add(a.z, a.y), sub(d.w, d.x))),
                  add(sub(qq, ww), mul(sub(a.z, a.y), sub(d.y, d.z)))};
    };
    auto conjugate = [&](Quat a) {
      return Quat{op1(OpCode::kNeg, a.x), op1(OpCode::kNeg, a.y), op1(OpCode::kNeg, a.z), a.w};
    };
    // quat_apply: v + w t + xyz x t, with t = 2 (xyz x v)
    auto apply = [&](Quat q, const V3& v) {
      const V3 xyz{q.x, q.y, q.z};
      V3 t = cross(xyz, v);
      for (Value& k : t) k = mul(k, c(2));
      const V3 u = cross(xyz, t);
      V3 out;
      for (int k = 0; k < 3; ++k) out[k] = add(add(v[k], mul(q.w, t[k])), u[k]);
      return out;
    };
    // quat_rotate(_inverse): v (2 w^2 - 1) +- (xyz x v) w 2 + xyz (xyz . v) 2
    auto rotate = [&](Quat q, const V3& v, bool inverse) {
      const Value s = sub(mul(c(2), mul(q.w, q.w)), c(1));
      const V3 xyz{q.x, q.y, q.z};
      const V3 cr = cross(xyz, v);
      const Value d = add(add(mul(q.x, v[0]), mul(q.y, v[1])), mul(q.z, v[2]));
      V3 out;
      for (int k = 0; k < 3; ++k) {
        const Value a = mul(v[k], s);
        const Value bb = mul(mul(cr[k], q.w), c(2));
        const Value cc = mul(mul(xyz[k], d), c(2));
        out[k] = add(inverse ? sub(a, bb) : add(a, bb), cc);
      }
      return out;
    };
    // normalize: x / max(|x|, eps)
    auto normalize = [&](const std::vector<Value>& xs, Value eps) {
      Value sq = mul(xs[0], xs[0]);
      for (size_t k = 1; k < xs.size(); ++k) sq = add(sq, mul(xs[k], xs[k]));
      const Value n = op2(OpCode::kMaximum, op1(OpCode::kSqrt, sq), eps);
      std::vector<Value> out;
      for (const Value& x : xs) out.push_back(div(x, n));
      return out;
    };
    auto elementwise3 = [&](auto f) {
      const LoweredValue ab = Map2(args[0], args[1], [](Value x, Value) { return x; });
      const LoweredValue abc = Map2(ab, args[2], [](Value x, Value) { return x; });
      LoweredValue out = abc;
      for (size_t i = 0; i < out.scalars.size(); ++i) {
        auto at = [&](const LoweredValue& l) { return l.scalars[l.scalars.size() == 1 ? 0 : i]; };
        out.scalars[i] = f(at(args[0]), at(args[1]), at(args[2]));
      }
      return out;
    };
    switch (b.op) {
      case BuiltinOp::kQuatMul: return quat(quat_mul(parts(args[0]), parts(args[1])));
      case BuiltinOp::kQuatConjugate: return quat(conjugate(parts(args[0])));
      case BuiltinOp::kQuatApply: return vector(apply(parts(args[0]), v3(args[1])));
      case BuiltinOp::kTfApply: {
        const V3 r = apply(parts(args[0]), v3(args[2]));
        const V3 t = v3(args[1]);
        return vector(V3{add(r[0], t[0]), add(r[1], t[1]), add(r[2], t[2])});
      }
      case BuiltinOp::kQuatRotate:
      case BuiltinOp::kQuatRotateInverse:
        return vector(rotate(parts(args[0]), v3(args[1]), b.op == BuiltinOp::kQuatRotateInverse));
      case BuiltinOp::kQuatAxis: {
        double axis = 0;
        if (call.args.size() > 2 && call.args[2]->type.constant)
          axis = *call.args[2]->type.constant;
        if (const Expr* k = kwarg("axis"); k && k->type.constant) axis = *k->type.constant;
        V3 basis{c(0), c(0), c(0)};
        basis[static_cast<size_t>(std::clamp(axis, 0.0, 2.0))] = c(1);
        return vector(rotate(parts(args[0]), basis, false));
      }
      case BuiltinOp::kNormalize: {
        Value eps = c(1e-9);
        if (args.size() > 1) eps = args[1].scalars[0];
        if (const Expr* k = kwarg("eps")) eps = LowerExpr(*k, state, "constant").scalars[0];
        return LoweredValue::Vector(normalize(args[0].scalars, eps));
      }
      case BuiltinOp::kQuatUnit: return LoweredValue::Vector(normalize(args[0].scalars, c(1e-9)));
      case BuiltinOp::kTensorClamp:
        return elementwise3([&](Value x, Value lo, Value hi) {
          return op2(OpCode::kMaximum, op2(OpCode::kMinimum, x, hi), lo);
        });
      case BuiltinOp::kScale:
        return elementwise3([&](Value x, Value lo, Value hi) {
          return add(mul(mul(c(0.5), add(x, c(1))), sub(hi, lo)), lo);
        });
      case BuiltinOp::kUnscale:
        return elementwise3([&](Value x, Value lo, Value hi) {
          return div(sub(sub(mul(c(2), x), hi), lo), sub(hi, lo));
        });
      case BuiltinOp::kNormalizeAngle:
        return Map1(args[0], [&](Value x) {
          return op2(OpCode::kArctan2, op1(OpCode::kSin, x), op1(OpCode::kCos, x));
        });
      case BuiltinOp::kQuatDiffRad: {
        const Quat m = quat_mul(parts(args[0]), conjugate(parts(args[1])));
        const Value n = op1(OpCode::kSqrt, add(add(mul(m.x, m.x), mul(m.y, m.y)), mul(m.z, m.z)));
        return LoweredValue::Scalar(
            mul(c(2), op1(OpCode::kArcsin, op2(OpCode::kMinimum, n, c(1)))));
      }
      case BuiltinOp::kGetEulerXyz: {
        const Quat q = parts(args[0]);
        const double two_pi = 2 * std::numbers::pi;
        const Value sinr = mul(c(2), add(mul(q.w, q.x), mul(q.y, q.z)));
        const Value cosr =
            add(sub(sub(mul(q.w, q.w), mul(q.x, q.x)), mul(q.y, q.y)), mul(q.z, q.z));
        const Value roll = op2(OpCode::kArctan2, sinr, cosr);
        const Value sinp = mul(c(2), sub(mul(q.w, q.y), mul(q.z, q.x)));
        // upstream's copysign(pi / 2, sinp) is |pi / 2| * sign(sinp)
        const Value edge = mul(c(std::numbers::pi / 2), op1(OpCode::kSign, sinp));
        const Value pitch =
            graph_.Op(OpCode::kSelect, op2(OpCode::kGe, op1(OpCode::kAbs, sinp), c(1)), edge,
                      op1(OpCode::kArcsin, sinp), sp);
        const Value siny = mul(c(2), add(mul(q.w, q.z), mul(q.x, q.y)));
        const Value cosy =
            sub(sub(add(mul(q.w, q.w), mul(q.x, q.x)), mul(q.y, q.y)), mul(q.z, q.z));
        const Value yaw = op2(OpCode::kArctan2, siny, cosy);
        LoweredValue t;
        t.kind = LoweredValue::kTuple;
        for (Value angle : {roll, pitch, yaw})
          t.elements.push_back(LoweredValue::Scalar(op2(OpCode::kMod, angle, c(two_pi))));
        return t;
      }
      case BuiltinOp::kQuatFromEulerXyz: {
        const Value roll = args[0].scalars[0], pitch = args[1].scalars[0], yaw = args[2].scalars[0];
        const Value cy = op1(OpCode::kCos, mul(yaw, c(0.5))),
                    sy = op1(OpCode::kSin, mul(yaw, c(0.5)));
        const Value cr = op1(OpCode::kCos, mul(roll, c(0.5))),
                    sr = op1(OpCode::kSin, mul(roll, c(0.5)));
        const Value cp = op1(OpCode::kCos, mul(pitch, c(0.5)));
        const Value spv = op1(OpCode::kSin, mul(pitch, c(0.5)));
        return quat(Quat{sub(mul(mul(cy, sr), cp), mul(mul(sy, cr), spv)),
                         add(mul(mul(cy, cr), spv), mul(mul(sy, sr), cp)),
                         sub(mul(mul(sy, cr), cp), mul(mul(cy, sr), spv)),
                         add(mul(mul(cy, cr), cp), mul(mul(sy, sr), spv))});
      }
      case BuiltinOp::kQuatFromAngleAxis: {
        const Value theta = div(args[0].scalars[0], c(2));
        const std::vector<Value> axis = normalize(args[1].scalars, c(1e-9));
        const Value s = op1(OpCode::kSin, theta);
        // upstream concatenates x, y, z, w and normalises in that order
        std::vector<Value> q = {mul(axis[0], s), mul(axis[1], s), mul(axis[2], s),
                                op1(OpCode::kCos, theta)};
        q = normalize(q, c(1e-9));
        return quat(Quat{q[0], q[1], q[2], q[3]});
      }
      default: break;
    }
    return LoweredValue::Scalar(Constant(std::nan("")));
  }

  // the numbers in a vector, or in a list / tuple of scalars
  static std::vector<Value> Flatten(const LoweredValue& v) {
    if (v.kind == LoweredValue::kNumber) return v.scalars;
    std::vector<Value> out;
    for (const LoweredValue& e : v.elements) {
      for (const Value& x : Flatten(e)) out.push_back(x);
    }
    return out;
  }

  LoweredValue CallUser(const Function& fn, const Expr& call, BlockState& caller) {
    BlockState state;
    std::vector<bool> have(fn.params.size(), false);
    for (size_t i = 1; i < call.args.size() && i - 1 < fn.params.size(); ++i) {
      state.variables[fn.params[i - 1].name] = LowerExpr(*call.args[i], caller, "constant");
      have[i - 1] = true;
    }
    for (size_t k = 0; k < call.keywords.size(); ++k) {
      for (size_t i = 0; i < fn.params.size(); ++i) {
        if (fn.params[i].name == call.keywords[k]) {
          state.variables[fn.params[i].name] = LowerExpr(*call.kwargs[k], caller, "constant");
          have[i] = true;
        }
      }
    }
    for (size_t i = 0; i < fn.params.size(); ++i) {
      if (!have[i] && fn.params[i].default_value) {
        role_name_ = IsLiteral(*fn.params[i].default_value) ? fn.params[i].name : "";
        state.variables[fn.params[i].name] =
            LowerExpr(*fn.params[i].default_value, state, "constant");
        role_name_.clear();
      }
    }
    const Stmt* saved = last_return_;
    last_return_ = nullptr;  // components come from the reward function only
    LowerBlock(fn.body, state);
    last_return_ = saved;
    return state.returned_mask ? state.returned : LoweredValue::None();
  }

  // --- the outputs ---

  // The total and the components: the dict of `(total, {name: term})`, or the
  // terms of the last return's sum when it has two or more.
  std::unique_ptr<runtime::Program> Emit(BlockState& state) {
    LoweredValue total = state.returned;
    std::vector<ComponentValue> components;
    if (total.kind == LoweredValue::kTuple && total.elements.size() == 2 &&
        total.elements[1].kind == LoweredValue::kDict) {
      const LoweredValue& dict = total.elements[1];
      for (size_t i = 0; i < dict.keys.size(); ++i) {
        components.push_back(
            {dict.keys[i], dict.values[i].scalars.empty() ? Constant(0) : dict.values[i].scalars[0],
             false});
      }
      total = total.elements[0];
    } else if (last_return_ != nullptr && single_return_ && last_return_->value) {
      const Expr* value = last_return_->value.get();
      if (total.kind == LoweredValue::kTuple && total.elements.size() == 2) {
        total = total.elements[0];  // `reward, reset`: the termination flag is not used (W0104)
        if (value->kind == ExprKind::kTuple && value->args.size() == 2)
          value = value->args[0].get();
      }
      const DefinitionOf definition = [&](const Expr& name) -> const Expr* {
        auto it = defs_at_return_.find(name.text);
        return it == defs_at_return_.end() ? nullptr : it->second;
      };
      for (const Term& t : DecomposeSum(*value, definition, src_)) {
        auto it = lowered_.find(t.expr);
        if (it == lowered_.end() || it->second.kind != LoweredValue::kNumber ||
            it->second.scalars.size() != 1)
          continue;
        components.push_back({t.name, it->second.scalars[0], t.negated});
      }
      if (components.size() < 2) components.clear();  // a single term is the total itself
    } else if (total.kind == LoweredValue::kTuple && total.elements.size() == 2) {
      total = total.elements[0];  // `reward, reset` on one of several returns (W0104)
    }
    const Value total_value = total.kind == LoweredValue::kNumber && !total.scalars.empty()
                                  ? total.scalars[0]
                                  : Constant(std::nan(""));
    return EmitProgram(graph_, total_value, components, layout_);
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
  ValueGraph graph_;
  std::map<std::string, const Function*> functions_;
  std::map<std::string, LoweredValue> module_constants_;
  std::unordered_map<const Expr*, LoweredValue>
      lowered_;  // each expression as last lowered (for the components)
  std::map<std::string, const Expr*> defs_at_return_;
  const Stmt* last_return_ = nullptr;
  bool single_return_ = false;
  std::string role_name_;  // the variable a literal is directly assigned to
};

}  // namespace

std::unique_ptr<runtime::Program> Lower(const Module& module, const CheckResult& check,
                                        const SourceFile& source, const tasks::TaskSpec& task,
                                        const runtime::ObsLayout& layout) {
  assert(check.entry != nullptr && "lowering needs a checked module with an entry function");
  Lowerer lowerer(module, check, source, task, layout);
  lowerer.FindLastReturn();
  return lowerer.Run();
}

std::unique_ptr<runtime::Program> LowerDifference(const Expr& plus, const Expr* minus,
                                                  const SourceFile& source,
                                                  const tasks::TaskSpec& task,
                                                  const runtime::ObsLayout& layout) {
  static const Module empty;
  static const CheckResult no_entry;
  Lowerer lowerer(empty, no_entry, source, task, layout);
  return lowerer.RunDifference(plus, minus);
}

}  // namespace rewardc::compiler
