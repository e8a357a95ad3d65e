// The value graph of the lowering: scalar operations over observables,
// parameters and constants, built one node at a time.
//
// Consumes: the lowering's requests (an observable component, a literal that
// becomes a parameter, an operation on values). Produces: two node lists, the
// uniform nodes (values that depend on parameters only, computed once per
// call) and the varying nodes (one value per env), and the parameter table.
// Constants are folded as nodes are made and equal nodes are made once, so
// the graph is already free of common subexpressions when compiler/emit.h
// schedules it.
#pragma once

#include <bit>
#include <cstdint>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

#include "compiler/ast.h"
#include "compiler/source.h"
#include "runtime/program.h"

namespace rewardc::compiler {

// A scalar value: a compile-time constant, a uniform node or a varying node.
struct Value {
  enum Kind : uint8_t { kConstant, kUniform, kVarying } kind = kConstant;
  double constant = 0;  // kConstant: the number
  uint32_t id = 0;      // kUniform, kVarying: the node's index in its list
  bool operator==(const Value& o) const {
    return kind == o.kind && (kind == kConstant ? std::bit_cast<uint64_t>(constant) ==
                                                      std::bit_cast<uint64_t>(o.constant)
                                                : id == o.id);
  }
};
inline Value Constant(double c) { return Value{Value::kConstant, c, 0}; }

// A node: an operation on up to three operands (a, b, c, as the runtime's
// instructions name them), an observable component, or a parameter.
struct Node {
  enum Kind : uint8_t { kOp, kObservable, kParam } kind = kOp;
  runtime::OpCode code = runtime::OpCode::kCopy;
  Value a, b, c;
  uint32_t index = 0;  // kObservable: the component in the layout; kParam: the parameter slot
  Span span;           // the source text the node computes
};

class ValueGraph {
 public:
  std::vector<Node> varying;  // in creation order, which is a topological order
  std::vector<Node> uniform;
  std::vector<runtime::Param> params;

  // Component `component` of the observation layout (one node for each).
  Value Observable(uint32_t component);

  // The parameter for the literal (one slot per literal, even when an unrolled
  // loop lowers it several times). name is the variable the literal is
  // assigned to, or empty: then the parameter is named role@line:col.
  Value Param(const Expr& literal, const SourceFile& source, const std::string& name,
              const std::string& role);

  // The parameter for a tunable task constant (tasks::IsTunableConstant):
  // one slot per name, however often the reward reads it.
  Value TaskConstant(const std::string& name, double value, int line, int column);

  // The parameter a value is, if it is one directly.
  runtime::Param* AsParam(const Value& v);

  // `code` applied to the operands: folded when all are constants, shared
  // when an equal node exists, uniform when no operand varies.
  Value Op(runtime::OpCode code, Value a, Value b = Constant(0), Value c = Constant(0),
           Span span = {});

 private:
  // What makes two operation nodes equal.
  struct NodeKey {
    bool uniform;
    int code;
    uint64_t a, b, c;  // the operands, encoded (EncodeOperand in value_graph.cc)
    bool operator<(const NodeKey& o) const;
  };
  std::map<NodeKey, Value> made_;
  std::unordered_map<uint32_t, Value> observable_of_;  // by layout component
  std::unordered_map<uint32_t, Value> param_of_;       // by the literal's first byte
  std::map<std::string, Value> task_constant_of_;      // by name
};

}  // namespace rewardc::compiler
