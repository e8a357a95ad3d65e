#include "compiler/emit.h"

#include <algorithm>
#include <bit>
#include <functional>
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

// What each literal does, for the tuner (runtime::Param::compared_with and
// ::product), read from the value graph before multiply-adds are fused.
void AnnotateParams(ValueGraph& graph, const Liveness& liveness, Value total,
                    const std::vector<ComponentValue>& components,
                    const std::vector<std::string>& obs_names) {
  // nodes numbered uniform first, then varying
  const size_t nu = graph.uniform.size(), n_all = nu + graph.varying.size();
  auto id = [&](const Value& v) -> int {
    if (v.kind == Value::kConstant) return -1;
    return static_cast<int>(v.kind == Value::kUniform ? v.id : nu + v.id);
  };
  auto node = [&](size_t i) -> const Node& {
    return i < nu ? graph.uniform[i] : graph.varying[i - nu];
  };
  auto live = [&](size_t i) { return i < nu ? liveness.uniform[i] : liveness.varying[i - nu]; };
  auto operands = [](const Node& n) {
    std::vector<Value> ops = {n.a, n.b, n.c};
    ops.resize(runtime::Arity(n.code));
    return ops;
  };
  std::vector<int> readers(n_all, 0);
  for (size_t i = 0; i < n_all; ++i) {
    if (!live(i) || node(i).kind != Node::kOp) continue;
    for (const Value& o : operands(node(i))) {
      if (id(o) >= 0) ++readers[id(o)];
    }
  }
  if (id(total) >= 0) ++readers[id(total)];
  for (const ComponentValue& c : components) {
    if (id(c.value) >= 0) ++readers[id(c.value)];
  }

  // the observable components each varying value reads (creation order is topological)
  std::vector<std::vector<uint32_t>> reads(graph.varying.size());
  for (size_t j = 0; j < graph.varying.size(); ++j) {
    const Node& n = graph.varying[j];
    if (n.kind == Node::kObservable) reads[j] = {n.index};
    if (n.kind != Node::kOp || !liveness.varying[j]) continue;
    for (const Value& o : operands(n)) {
      if (o.kind == Value::kVarying)
        reads[j].insert(reads[j].end(), reads[o.id].begin(), reads[o.id].end());
    }
    std::sort(reads[j].begin(), reads[j].end());
    reads[j].erase(std::unique(reads[j].begin(), reads[j].end()), reads[j].end());
  }
  // thresholds and bounds: a parameter (or its negation) beside observables
  auto param_of = [&](const Value& v) -> int {
    if (v.kind != Value::kUniform) return -1;
    const Node* n = &graph.uniform[v.id];
    if (n->kind == Node::kOp && n->code == OpCode::kNeg && n->a.kind == Value::kUniform)
      n = &graph.uniform[n->a.id];
    return n->kind == Node::kParam ? static_cast<int>(n->index) : -1;
  };
  std::vector<std::vector<uint32_t>> compared(graph.params.size());
  for (size_t j = 0; j < graph.varying.size(); ++j) {
    const Node& n = graph.varying[j];
    if (!liveness.varying[j] || n.kind != Node::kOp) continue;
    switch (n.code) {
      case OpCode::kLt:
      case OpCode::kLe:
      case OpCode::kGt:
      case OpCode::kGe:
      case OpCode::kEq:
      case OpCode::kNe:
      case OpCode::kMinimum:
      case OpCode::kMaximum:
      case OpCode::kPyMin:
      case OpCode::kPyMax:
      case OpCode::kClip: break;
      default: continue;
    }
    const std::vector<Value> ops = operands(n);
    for (size_t k = 0; k < ops.size(); ++k) {
      const int p = param_of(ops[k]);
      if (p < 0) continue;
      for (size_t m = 0; m < ops.size(); ++m) {
        if (m != k && ops[m].kind == Value::kVarying)
          compared[p].insert(compared[p].end(), reads[ops[m].id].begin(), reads[ops[m].id].end());
      }
    }
  }
  for (size_t p = 0; p < graph.params.size(); ++p) {
    std::sort(compared[p].begin(), compared[p].end());
    compared[p].erase(std::unique(compared[p].begin(), compared[p].end()), compared[p].end());
    graph.params[p].compared_with.clear();
    for (uint32_t c : compared[p]) graph.params[p].compared_with.push_back(obs_names[c]);
  }

  // products: a product, quotient or negation joins the single-use products
  // and parameters it is made of
  std::vector<size_t> parent(n_all);
  for (size_t i = 0; i < n_all; ++i) parent[i] = i;
  std::function<size_t(size_t)> find = [&](size_t i) {
    return parent[i] == i ? i : parent[i] = find(parent[i]);
  };
  auto scales = [&](const Node& n) {
    return n.kind == Node::kOp &&
           (n.code == OpCode::kMul || n.code == OpCode::kDiv || n.code == OpCode::kNeg);
  };
  std::vector<bool> has_product(n_all, false);
  for (size_t i = 0; i < n_all; ++i) {
    if (!live(i) || !scales(node(i))) continue;
    for (const Value& o : operands(node(i))) {
      const int j = id(o);
      if (j >= 0 && readers[j] == 1 && (scales(node(j)) || node(j).kind == Node::kParam))
        parent[find(j)] = find(i);
    }
  }
  for (size_t i = 0; i < n_all; ++i) {
    if (live(i) && node(i).kind == Node::kOp &&
        (node(i).code == OpCode::kMul || node(i).code == OpCode::kDiv))
      has_product[find(i)] = true;
  }
  std::map<size_t, int> product_id;
  for (size_t i = 0; i < nu; ++i) {
    const Node& n = graph.uniform[i];
    if (n.kind != Node::kParam) continue;
    runtime::Param& p = graph.params[n.index];
    p.product = -1;
    if (!liveness.uniform[i] || readers[i] != 1 || !has_product[find(i)]) continue;
    auto [it, added] = product_id.emplace(find(i), static_cast<int>(product_id.size()));
    p.product = it->second;
  }
}

// Drops the parameters of task constants no output reads (a dict's other
// entries, a constant read only where the result is not used): the program
// lists a task constant when the reward's value depends on it. A reward's
// literals all stay, read or not: they are text of the source.
void DropUnreadTaskConstants(ValueGraph& graph, const Liveness& live) {
  std::vector<int> new_index(graph.params.size(), -1);
  std::vector<bool> read(graph.params.size(), false);
  for (size_t i = 0; i < graph.uniform.size(); ++i) {
    if (graph.uniform[i].kind == Node::kParam && live.uniform[i])
      read[graph.uniform[i].index] = true;
  }
  std::vector<runtime::Param> kept;
  for (size_t p = 0; p < graph.params.size(); ++p) {
    if (graph.params[p].task_constant && !read[p]) continue;
    new_index[p] = static_cast<int>(kept.size());
    kept.push_back(std::move(graph.params[p]));
  }
  for (Node& n : graph.uniform) {
    if (n.kind != Node::kParam) continue;
    if (new_index[n.index] >= 0) {
      n.index = static_cast<uint32_t>(new_index[n.index]);
    } else {  // dead: a node the emitter skips
      n = Node{};
      n.a = Constant(0);
    }
  }
  graph.params = std::move(kept);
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
  for (const runtime::ObsField& f : layout.fields()) {
    for (int k = 0; k < f.dim; ++k) {
      prog->obs_names.push_back(f.dim == 1 ? f.name : fmt::format("{}[{}]", f.name, k));
    }
  }
  const Liveness before_fusion = MarkLive(graph, total, components);
  DropUnreadTaskConstants(graph, before_fusion);
  AnnotateParams(graph, before_fusion, total, components, prog->obs_names);
  FuseMultiplyAdd(graph, before_fusion.varying, total, components);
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
  prog->Finalize();
  return prog;
}

}  // namespace rewardc::compiler
