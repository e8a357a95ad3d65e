#include "compiler/emit.h"

#include <algorithm>
#include <bit>
#include <map>

#include <fmt/format.h>

namespace rewardc::compiler {
namespace {

using runtime::OpCode;

// Which nodes an output reaches, for each list.
struct Liveness {
  std::vector<bool> uniform;
  std::vector<bool> varying;
};

Liveness MarkLive(const ValueGraph& graph, Value total,
                  const std::vector<ComponentValue>& components) {
  Liveness live;
  live.uniform.assign(graph.uniform.size(), false);
  live.varying.assign(graph.varying.size(), false);
  std::vector<Value> stack = {total};
  for (const ComponentValue& c : components) stack.push_back(c.value);
  while (!stack.empty()) {
    const Value v = stack.back();
    stack.pop_back();
    if (v.kind == Value::kConstant) continue;
    std::vector<bool>& list = v.kind == Value::kUniform ? live.uniform : live.varying;
    if (list[v.id]) continue;
    list[v.id] = true;
    const Node& n = v.kind == Value::kUniform ? graph.uniform[v.id] : graph.varying[v.id];
    if (n.kind == Node::kOp) {
      stack.push_back(n.a);
      stack.push_back(n.b);
      stack.push_back(n.c);
    }
  }
  return live;
}

// x * y + z in one instruction instead of two, where the product has no other
// reader.
void FuseMultiplyAdd(ValueGraph& graph, const std::vector<bool>& live, Value total,
                     const std::vector<ComponentValue>& components) {
  std::vector<int> readers(graph.varying.size(), 0);
  auto read = [&](const Value& v) {
    if (v.kind == Value::kVarying) ++readers[v.id];
  };
  for (size_t i = 0; i < graph.varying.size(); ++i) {
    if (!live[i] || graph.varying[i].kind != Node::kOp) continue;
    read(graph.varying[i].a);
    read(graph.varying[i].b);
    read(graph.varying[i].c);
  }
  read(total);
  for (const ComponentValue& c : components) read(c.value);
  auto product = [&](const Value& v) -> const Node* {
    if (v.kind != Value::kVarying || readers[v.id] != 1) return nullptr;
    const Node& n = graph.varying[v.id];
    return n.kind == Node::kOp && n.code == OpCode::kMul ? &n : nullptr;
  };
  for (size_t i = 0; i < graph.varying.size(); ++i) {
    Node& n = graph.varying[i];
    if (!live[i] || n.kind != Node::kOp || (n.code != OpCode::kAdd && n.code != OpCode::kSub))
      continue;
    if (const Node* p = product(n.a)) {  // x*y + z, x*y - z
      n.code = n.code == OpCode::kAdd ? OpCode::kMulAdd : OpCode::kMulSub;
      n.c = n.b;
      n.b = p->b;
      n.a = p->a;
    } else if (const Node* q = product(n.b)) {  // z + x*y, z - x*y
      const Value z = n.a;
      if (n.code == OpCode::kAdd) {
        n.code = OpCode::kMulAdd;
        n.a = q->a;
        n.b = q->b;
        n.c = z;
      } else {
        n.code = OpCode::kSubMul;
        n.b = q->a;
        n.c = q->b;
      }
    }
  }
}

}  // namespace

std::unique_ptr<runtime::Program> EmitProgram(ValueGraph& graph, Value total,
                                              const std::vector<ComponentValue>& components,
                                              const runtime::ObsLayout& layout) {
  auto prog = std::make_unique<runtime::Program>();
  FuseMultiplyAdd(graph, MarkLive(graph, total, components).varying, total, components);
  const Liveness live = MarkLive(graph, total, components);  // the fused products are dead now

  // uniform table: parameters, then constants, then computed values
  prog->params = graph.params;
  std::vector<uint32_t> uniform_slot(graph.uniform.size(), 0);
  std::map<uint64_t, uint32_t> constant_slot;  // by the constant's bits
  auto push_uniform = [&](double init) {
    prog->uniform_init.push_back(init);
    return static_cast<uint32_t>(prog->uniform_init.size() - 1);
  };
  prog->param_uniform.assign(graph.params.size(), 0);
  for (size_t i = 0; i < graph.uniform.size(); ++i) {
    if (graph.uniform[i].kind == Node::kParam) {
      uniform_slot[i] = push_uniform(graph.params[graph.uniform[i].index].value);
      prog->param_uniform[graph.uniform[i].index] = static_cast<int>(uniform_slot[i]);
    }
  }
  auto constant = [&](double c) {
    const uint64_t bits = std::bit_cast<uint64_t>(c);
    auto it = constant_slot.find(bits);
    if (it != constant_slot.end()) return it->second;
    const uint32_t s = push_uniform(c);
    constant_slot[bits] = s;
    return s;
  };

  // varying schedule: creation order, and the position of each node's last reader
  std::vector<int> last_read(graph.varying.size(), -1);
  std::vector<uint32_t> order;
  for (size_t i = 0; i < graph.varying.size(); ++i) {
    if (live.varying[i] && graph.varying[i].kind == Node::kOp)
      order.push_back(static_cast<uint32_t>(i));
  }
  for (size_t pos = 0; pos < order.size(); ++pos) {
    const Node& n = graph.varying[order[pos]];
    for (const Value* v : {&n.a, &n.b, &n.c}) {
      if (v->kind == Value::kVarying) last_read[v->id] = static_cast<int>(pos);
    }
  }
  auto mark_output = [&](const Value& v) {
    if (v.kind == Value::kVarying)
      last_read[v.id] = static_cast<int>(order.size());  // live to the end
  };
  mark_output(total);
  for (const ComponentValue& c : components) mark_output(c.value);

  std::vector<uint32_t> reg(graph.varying.size(), 0);
  std::vector<uint32_t> free_regs;
  uint32_t num_regs = 0;
  auto operand = [&](const Value& v) -> runtime::Operand {
    if (v.kind == Value::kConstant) return {runtime::Source::kUniform, constant(v.constant)};
    if (v.kind == Value::kUniform) return {runtime::Source::kUniform, uniform_slot[v.id]};
    const Node& n = graph.varying[v.id];
    if (n.kind == Node::kObservable) return {runtime::Source::kObs, n.index};
    return {runtime::Source::kRegister, reg[v.id]};
  };
  // uniform code (after the constants it reads have slots)
  for (size_t i = 0; i < graph.uniform.size(); ++i) {
    const Node& n = graph.uniform[i];
    if (!live.uniform[i] || n.kind != Node::kOp) continue;
    runtime::Instr in{n.code,       true,         0,         operand(n.a), operand(n.b),
                      operand(n.c), n.span.begin, n.span.end};
    uniform_slot[i] = push_uniform(0);
    in.dst = uniform_slot[i];
    prog->uniform_code.push_back(in);
  }
  for (size_t pos = 0; pos < order.size(); ++pos) {
    const uint32_t id = order[pos];
    const Node& n = graph.varying[id];
    runtime::Instr in{n.code,       false,        0,         operand(n.a), operand(n.b),
                      operand(n.c), n.span.begin, n.span.end};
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
    // operands read for the last time give their registers back (after dst was taken)
    std::vector<uint32_t> released;
    for (const Value* v : {&n.a, &n.b, &n.c}) {
      if (v->kind == Value::kVarying && graph.varying[v->id].kind == Node::kOp &&
          last_read[v->id] == static_cast<int>(pos)) {
        if (std::find(released.begin(), released.end(), v->id) == released.end()) {
          released.push_back(v->id);
          free_regs.push_back(reg[v->id]);
        }
      }
    }
    if (last_read[id] == -1) free_regs.push_back(r);  // never read (cannot happen for live nodes)
  }
  prog->num_registers = num_regs;
  prog->total = runtime::Output{"total", operand(total), false};
  for (const ComponentValue& c : components)
    prog->components.push_back(runtime::Output{c.name, operand(c.value), c.negated});
  for (const runtime::ObsField& f : layout.fields()) {
    for (int k = 0; k < f.dim; ++k) {
      prog->obs_names.push_back(f.dim == 1 ? f.name : fmt::format("{}[{}]", f.name, k));
    }
  }
  prog->Finalize();
  return prog;
}

}  // namespace rewardc::compiler
