#include "compiler/diagnostics.h"

#include <algorithm>
#include <cctype>
#include <utility>

namespace rewardc::compiler {

const std::vector<CodeInfo>& AllCodes() {
  static const std::vector<CodeInfo> codes = {
#define X(id, severity, summary, explanation) \
  CodeInfo{Code::id, #id, Severity::severity, summary, explanation},
#include "compiler/diagnostic_codes.def"
#undef X
  };
  return codes;
}

const CodeInfo& Info(Code code) { return AllCodes()[static_cast<size_t>(code)]; }

std::optional<Code> CodeFromId(std::string_view id) {
  std::string upper(id);
  for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  for (const CodeInfo& info : AllCodes()) {
    if (upper == info.id) return info.code;
  }
  return std::nullopt;
}

Diagnostic& DiagnosticSink::Emit(Code code, Span span, std::string message) {
  for (const Diagnostic& d : diags_) {
    if (d.code == code && d.span.begin == span.begin && d.span.end == span.end) {
      scratch_ = Diagnostic{};
      return scratch_;
    }
  }
  diags_.push_back(Diagnostic{code, Info(code).severity, std::move(message), span, {}, {}, {}});
  return diags_.back();
}

void DiagnosticSink::Remove(Code code, Span span, const std::string& message) {
  diags_.erase(std::remove_if(diags_.begin(), diags_.end(),
                              [&](const Diagnostic& d) {
                                return d.code == code && d.span.begin == span.begin &&
                                       d.span.end == span.end && d.message == message;
                              }),
               diags_.end());
}

int DiagnosticSink::error_count() const {
  return static_cast<int>(std::count_if(diags_.begin(), diags_.end(), [](const Diagnostic& d) {
    return d.severity == Severity::kError;
  }));
}

int DiagnosticSink::warning_count() const {
  return static_cast<int>(std::count_if(diags_.begin(), diags_.end(), [](const Diagnostic& d) {
    return d.severity == Severity::kWarning;
  }));
}

void DiagnosticSink::SortByPosition() {
  std::stable_sort(diags_.begin(), diags_.end(), [](const Diagnostic& a, const Diagnostic& b) {
    return a.span.begin < b.span.begin;
  });
}

int EditDistance(std::string_view a, std::string_view b) {
  // Damerau-Levenshtein (optimal string alignment), two rows plus one
  std::vector<int> prev2(b.size() + 1), prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = static_cast<int>(j);
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = static_cast<int>(i);
    for (size_t j = 1; j <= b.size(); ++j) {
      const int cost = a[i - 1] == b[j - 1] ? 0 : 1;
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        cur[j] = std::min(cur[j], prev2[j - 2] + 1);
      }
    }
    std::swap(prev2, prev);
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::vector<std::string> Suggest(std::string_view name,
                                 const std::vector<std::string>& candidates) {
  // accept distance up to a third of the longer name (at least 1, at most 4)
  std::vector<std::pair<int, std::string>> scored;
  for (const std::string& c : candidates) {
    if (c == name) continue;
    const int limit = std::clamp(static_cast<int>(std::max(name.size(), c.size())) / 3, 1, 4);
    // the distance is at least the difference in length: skip what cannot pass
    const size_t gap = name.size() > c.size() ? name.size() - c.size() : c.size() - name.size();
    if (gap > static_cast<size_t>(limit + 4)) continue;
    const int d = EditDistance(name, c);
    // a shared prefix or suffix of 4+ characters also counts as close
    bool related = false;
    if (name.size() >= 4 && c.size() >= 4) {
      related = c.compare(0, 4, name.substr(0, 4)) == 0 ||
                c.compare(c.size() - 4, 4, name.substr(name.size() - 4)) == 0;
    }
    if (d <= limit || (related && d <= limit + 4)) scored.emplace_back(d, c);
  }
  std::stable_sort(scored.begin(), scored.end(),
                   [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<std::string> out;
  for (size_t i = 0; i < scored.size() && i < 3; ++i) out.push_back(scored[i].second);
  return out;
}

}  // namespace rewardc::compiler
