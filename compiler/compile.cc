#include "compiler/compile.h"

#include <algorithm>

#include <fmt/format.h>

#include "compiler/components.h"
#include "compiler/lower.h"

namespace rewardc::compiler {

runtime::ObsLayout MakeLayout(const tasks::TaskSpec& task) {
  runtime::ObsLayout layout;
  for (const tasks::Observable& o : task.observables) layout.Add(o.name, o.dim);
  // after the observables, so a reward's offsets do not depend on them
  for (const tasks::Observable& o : task.eval_signals) layout.Add(o.name, o.dim);
  return layout;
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
