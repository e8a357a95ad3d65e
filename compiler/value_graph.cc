#include "compiler/value_graph.h"

#include <tuple>

#include <fmt/format.h>

#include "runtime/scalar_ops.h"

namespace rewardc::compiler {
namespace {

using runtime::OpCode;

// An operand as a number that is unique for each distinct value: a constant's
// bits (scrambled, so that they do not collide with node ids), or the node's
// list and index.
uint64_t EncodeOperand(const Value& v) {
  return v.kind == Value::kConstant ? std::bit_cast<uint64_t>(v.constant) ^ 0x9E3779B97F4A7C15ull
                                    : (static_cast<uint64_t>(v.kind) << 40) | v.id;
}

}  // namespace

bool ValueGraph::NodeKey::operator<(const NodeKey& o) const {
  return std::tie(uniform, code, a, b, c) < std::tie(o.uniform, o.code, o.a, o.b, o.c);
}

Value ValueGraph::Observable(uint32_t component) {
  auto it = observable_of_.find(component);
  if (it != observable_of_.end()) return it->second;
  Node n;
  n.kind = Node::kObservable;
  n.index = component;
  varying.push_back(n);
  const Value v{Value::kVarying, 0, static_cast<uint32_t>(varying.size() - 1)};
  observable_of_[component] = v;
  return v;
}

Value ValueGraph::Param(const Expr& literal, const SourceFile& source, const std::string& name,
                        const std::string& role) {
  auto it = param_of_.find(literal.span.begin);
  if (it != param_of_.end()) return it->second;
  runtime::Param p;
  const LineCol pos = source.Position(literal.span.begin);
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
  const Value v{Value::kUniform, 0, static_cast<uint32_t>(uniform.size() - 1)};
  param_of_[literal.span.begin] = v;
  return v;
}

Value ValueGraph::TaskConstant(const std::string& name, double value, int line, int column) {
  auto it = task_constant_of_.find(name);
  if (it != task_constant_of_.end()) return it->second;
  for (runtime::Param& q : params) {  // names are unique: a literal's gets its position
    if (q.name == name) q.name = fmt::format("{}@{}:{}", q.name, q.line, q.column);
  }
  runtime::Param p;
  p.name = name;
  p.role = "constant";  // until its use shows more (the lowering's Refine)
  p.value = p.original = value;
  p.task_constant = true;
  p.line = line;
  p.column = column;
  params.push_back(p);
  Node n;
  n.kind = Node::kParam;
  n.index = static_cast<uint32_t>(params.size() - 1);
  uniform.push_back(n);
  const Value v{Value::kUniform, 0, static_cast<uint32_t>(uniform.size() - 1)};
  task_constant_of_[name] = v;
  return v;
}

runtime::Param* ValueGraph::AsParam(const Value& v) {
  if (v.kind != Value::kUniform || uniform[v.id].kind != Node::kParam) return nullptr;
  return &params[uniform[v.id].index];
}

Value ValueGraph::Op(OpCode code, Value a, Value b, Value c, Span span) {
  const int arity = runtime::Arity(code);
  if (arity < 2) b = Constant(0);
  if (arity < 3) c = Constant(0);
  if (a.kind == Value::kConstant && b.kind == Value::kConstant && c.kind == Value::kConstant) {
    return Constant(runtime::ApplyScalar(code, a.constant, b.constant, c.constant));
  }
  if (code == OpCode::kSelect) {
    if (a.kind == Value::kConstant) return a.constant != 0 ? b : c;
    if (b == c) return b;
  }
  if (code == OpCode::kCopy) return a;
  const bool is_uniform =
      a.kind != Value::kVarying && b.kind != Value::kVarying && c.kind != Value::kVarying;
  const NodeKey key{is_uniform, static_cast<int>(code), EncodeOperand(a), EncodeOperand(b),
                    EncodeOperand(c)};
  auto it = made_.find(key);
  if (it != made_.end()) return it->second;  // a common subexpression
  Node n;
  n.code = code;
  n.a = a;
  n.b = b;
  n.c = c;
  n.span = span;
  std::vector<Node>& list = is_uniform ? uniform : varying;
  list.push_back(n);
  const Value v{is_uniform ? Value::kUniform : Value::kVarying, 0,
                static_cast<uint32_t>(list.size() - 1)};
  made_[key] = v;
  return v;
}

}  // namespace rewardc::compiler
