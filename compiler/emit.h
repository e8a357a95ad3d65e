// Emitting: a value graph to a runtime program.
//
// Consumes: the lowering's ValueGraph (compiler/value_graph.h), the value of
// the total and of each named component, and the observation layout.
// Produces: a runtime::Program (runtime/program.h): the uniform table
// (parameters, then constants, then values computed from them once per call),
// the uniform code, and the varying code over registers, with the outputs.
//
// Only what an output needs is emitted. A product read only by one sum is
// fused into it (x * y + z in one instruction: one pass over the batch less,
// the same roundings). Varying nodes are emitted in creation order and a
// register is reused as soon as its last reader has been emitted. Before the
// fusion, each parameter is annotated for the tuner: the observables it is
// compared with and the product it is a factor of (runtime::Param).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "compiler/value_graph.h"
#include "runtime/obs_layout.h"
#include "runtime/program.h"

namespace rewardc::compiler {

// A named output of the program other than the total.
struct ComponentValue {
  std::string name;
  Value value;
  bool negated = false;  // the term is subtracted from the total
};

// The program computing total and the components. The graph's varying nodes
// are rewritten by the multiply-add fusion.
std::unique_ptr<runtime::Program> EmitProgram(ValueGraph& graph, Value total,
                                              const std::vector<ComponentValue>& components,
                                              const runtime::ObsLayout& layout);

}  // namespace rewardc::compiler
