#include "compiler/rewrite.h"

#include <algorithm>
#include <bit>
#include <cmath>

#include <fmt/format.h>

namespace rewardc::compiler {

std::string FormatLiteral(double value, bool as_int) {
  if (std::isnan(value)) return "float('nan')";
  if (std::isinf(value)) return value > 0 ? "float('inf')" : "(-float('inf'))";
  std::string s;
  if (as_int && value == std::floor(value) && std::fabs(value) < 1e15) {
    s = fmt::format("{}", static_cast<long long>(value));
  } else {
    s = fmt::format("{}", value);  // shortest round-trip form
    if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  }
  return value < 0 ? "(" + s + ")" : s;
}

std::string RewriteParams(const SourceFile& source, const std::vector<runtime::Param>& params) {
  std::vector<const runtime::Param*> changed;
  for (const runtime::Param& p : params) {
    if (p.task_constant) continue;  // the task's: an overlay (tasks::FormatConstantOverlay)
    if (std::bit_cast<uint64_t>(p.value) != std::bit_cast<uint64_t>(p.original))
      changed.push_back(&p);
  }
  std::sort(changed.begin(), changed.end(),
            [](const auto* a, const auto* b) { return a->begin < b->begin; });
  const std::string& text = source.text();
  std::string out;
  out.reserve(text.size() + 16 * changed.size());
  size_t pos = 0;
  for (const runtime::Param* p : changed) {
    const size_t b = source.ByteOffset(p->begin);
    const size_t e = source.ByteOffset(p->end);
    if (b < pos) continue;  // overlapping spans cannot happen; be safe
    out.append(text, pos, b - pos);
    out += FormatLiteral(p->value, p->is_int);
    pos = e;
  }
  out.append(text, pos, std::string::npos);
  return out;
}

}  // namespace rewardc::compiler
