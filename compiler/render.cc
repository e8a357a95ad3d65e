#include "compiler/render.h"

#include <algorithm>
#include <cctype>
#include <map>

#include <fmt/format.h>

namespace rewardc::compiler {
namespace {

constexpr int kTabWidth = 4;  // tabs in a displayed source line

// The display column (0-based) of a 1-based code point column, with tabs expanded.
int DisplayColumn(std::string_view line, int column) {
  int col = 0;
  int cp = 1;
  for (size_t i = 0; i < line.size() && cp < column; ++i) {
    const auto c = static_cast<unsigned char>(line[i]);
    if ((c & 0xC0) == 0x80) continue;
    col = line[i] == '\t' ? (col / kTabWidth + 1) * kTabWidth : col + 1;
    ++cp;
  }
  return col + (column - cp);
}

std::string Expand(std::string_view line) {
  std::string out;
  int col = 0;
  for (char c : line) {
    if (c == '\t') {
      const int next = (col / kTabWidth + 1) * kTabWidth;
      out.append(next - col, ' ');
      col = next;
    } else {
      out += c == '\x1A' ? '?' : c;
      if ((static_cast<unsigned char>(c) & 0xC0) != 0x80) ++col;
    }
  }
  return out;
}

struct Style {
  const char* error;
  const char* warning;
  const char* note;
  const char* bold;
  const char* blue;
  const char* reset;
};

// Longest source line shown whole; longer ones are cut to a window around the mark.
constexpr int kMaxShownColumns = 120;

void Snippet(const SourceFile& src, Span span, char mark, const std::string& label,
             const char* color, const Style& st, int gutter, std::string& out) {
  const LineCol a = src.Position(span.begin);
  const LineCol b = src.Position(span.end);
  const std::string_view line = src.Line(a.line);
  std::string shown = Expand(line);
  int from = DisplayColumn(line, a.column);
  int to = b.line == a.line ? DisplayColumn(line, b.column) : static_cast<int>(shown.size());
  if (to <= from) to = from + 1;
  if (static_cast<int>(shown.size()) > kMaxShownColumns) {
    // a window of the line around the mark, with `...` where it was cut (ASCII-safe cut)
    const int start = std::max(0, from - kMaxShownColumns / 3);
    const int len = std::min<int>(kMaxShownColumns, static_cast<int>(shown.size()) - start);
    std::string window = (start > 0 ? "..." : "") + shown.substr(start, len);
    if (start + len < static_cast<int>(shown.size())) window += "...";
    const int shift = start - (start > 0 ? 3 : 0);
    from -= shift;
    to = std::min(to - shift, static_cast<int>(window.size()));
    if (to <= from) to = from + 1;
    shown = window;
  }
  out += fmt::format("{}{:>{}} |{} {}\n", st.blue, a.line, gutter, st.reset, shown);
  out += fmt::format("{}{:>{}} |{} {}{}{}", st.blue, "", gutter, st.reset, std::string(from, ' '),
                     color, std::string(to - from, mark));
  if (!label.empty()) out += " " + label;
  out += fmt::format("{}\n", st.reset);
}

}  // namespace

const char* SeverityName(Severity s) {
  switch (s) {
    case Severity::kError: return "error";
    case Severity::kWarning: return "warning";
    case Severity::kNote: return "note";
  }
  return "?";
}

std::string Summary(int errors, int warnings) {
  std::vector<std::string> parts;
  if (errors) parts.push_back(fmt::format("{} error{}", errors, errors == 1 ? "" : "s"));
  if (warnings) parts.push_back(fmt::format("{} warning{}", warnings, warnings == 1 ? "" : "s"));
  std::string s;
  for (size_t i = 0; i < parts.size(); ++i) s += (i ? ", " : "") + parts[i];
  return s;
}

std::string RenderText(const SourceFile& src, const std::vector<Diagnostic>& diags,
                       const RenderOptions& options) {
  Style st{"", "", "", "", "", ""};
  if (options.color)
    st = Style{"\x1b[1;31m", "\x1b[1;33m", "\x1b[1;36m", "\x1b[1m", "\x1b[1;34m", "\x1b[0m"};
  std::string out;
  for (const Diagnostic& d : diags) {
    const LineCol pos = src.Position(d.span.begin);
    const char* color = d.severity == Severity::kError     ? st.error
                        : d.severity == Severity::kWarning ? st.warning
                                                           : st.note;
    out += fmt::format("{}{}:{}:{}:{} {}{}[{}]{}: {}{}{}\n", st.bold, src.name(), pos.line,
                       pos.column, st.reset, color, SeverityName(d.severity), Info(d.code).id,
                       st.reset, st.bold, d.message, st.reset);
    int max_line = pos.line;
    for (const Label& l : d.labels) max_line = std::max(max_line, src.Position(l.span.begin).line);
    const int gutter = static_cast<int>(std::to_string(max_line).size()) + 1;
    if (src.size() > 0 || !src.text().empty()) {
      Snippet(src, d.span, '^', "", color, st, gutter, out);
      for (const Label& l : d.labels)
        Snippet(src, l.span, '-', l.message, st.blue, st, gutter, out);
    }
    for (const std::string& h : d.helps)
      out += fmt::format("{:>{}} = {}help{}: {}\n", "", gutter, st.bold, st.reset, h);
    for (const std::string& n : d.notes)
      out += fmt::format("{:>{}} = {}note{}: {}\n", "", gutter, st.bold, st.reset, n);
  }
  return out;
}

nlohmann::json RenderJson(const SourceFile& src, const std::vector<Diagnostic>& diags) {
  nlohmann::json list = nlohmann::json::array();
  int errors = 0;
  int warnings = 0;
  for (const Diagnostic& d : diags) {
    const LineCol a = src.Position(d.span.begin);
    const LineCol b = src.Position(d.span.end);
    nlohmann::json notes = nlohmann::json::array();
    for (const std::string& h : d.helps) notes.push_back("help: " + h);
    for (const std::string& n : d.notes) notes.push_back(n);
    nlohmann::json labels = nlohmann::json::array();
    for (const Label& l : d.labels) {
      const LineCol la = src.Position(l.span.begin);
      const LineCol lb = src.Position(l.span.end);
      labels.push_back({{"message", l.message},
                        {"line", la.line},
                        {"column", la.column},
                        {"end_line", lb.line},
                        {"end_column", lb.column}});
    }
    list.push_back({{"severity", SeverityName(d.severity)},
                    {"code", Info(d.code).id},
                    {"message", d.message},
                    {"line", a.line},
                    {"column", a.column},
                    {"end_line", b.line},
                    {"end_column", b.column},
                    {"labels", labels},
                    {"notes", notes}});
    errors += d.severity == Severity::kError;
    warnings += d.severity == Severity::kWarning;
  }
  return {{"file", src.name()}, {"diagnostics", list}, {"errors", errors}, {"warnings", warnings}};
}

std::string SarifUri(const std::string& path) {
  std::string out = !path.empty() && path[0] == '/' ? "file://" : "";
  for (const char c : path) {
    const auto u = static_cast<unsigned char>(c);
    if (std::isalnum(u) || c == '-' || c == '.' || c == '_' || c == '~' || c == '/') {
      out += c;
    } else {
      out += fmt::format("%{:02X}", u);
    }
  }
  return out;
}

namespace {

const char* SarifLevel(Severity s) {
  switch (s) {
    case Severity::kError: return "error";
    case Severity::kWarning: return "warning";
    case Severity::kNote: return "note";
  }
  return "none";
}

nlohmann::json SarifRegion(const SourceFile& src, Span span) {
  const LineCol a = src.Position(span.begin);
  const LineCol b = src.Position(span.end);
  nlohmann::json region = {{"startLine", a.line}, {"startColumn", a.column}};
  if (span.end > span.begin) {
    region["endLine"] = b.line;
    region["endColumn"] = b.column;
  }
  return region;
}

nlohmann::json SarifLocation(const SourceFile& src, Span span, const std::string& uri) {
  return {{"physicalLocation",
           {{"artifactLocation", {{"uri", uri}}}, {"region", SarifRegion(src, span)}}}};
}

}  // namespace

nlohmann::json RenderSarif(const std::vector<SarifFile>& files, const std::string& version) {
  nlohmann::json rules = nlohmann::json::array();
  std::map<std::string, int> rule_index;
  for (const CodeInfo& info : AllCodes()) {
    rule_index[info.id] = static_cast<int>(rules.size());
    rules.push_back({{"id", info.id},
                     {"shortDescription", {{"text", info.summary}}},
                     {"fullDescription", {{"text", info.explanation}}},
                     {"defaultConfiguration", {{"level", SarifLevel(info.severity)}}}});
  }
  nlohmann::json results = nlohmann::json::array();
  nlohmann::json artifacts = nlohmann::json::array();
  for (const SarifFile& file : files) {
    const std::string uri = SarifUri(file.source->name());
    artifacts.push_back({{"location", {{"uri", uri}}}});
    for (const Diagnostic& d : *file.diagnostics) {
      std::string text = d.message;
      for (const std::string& h : d.helps) text += "\nhelp: " + h;
      for (const std::string& n : d.notes) text += "\nnote: " + n;
      nlohmann::json result = {{"ruleId", Info(d.code).id},
                               {"ruleIndex", rule_index[Info(d.code).id]},
                               {"level", SarifLevel(d.severity)},
                               {"message", {{"text", text}}},
                               {"locations", {SarifLocation(*file.source, d.span, uri)}}};
      if (!d.labels.empty()) {
        nlohmann::json related = nlohmann::json::array();
        for (size_t i = 0; i < d.labels.size(); ++i) {
          nlohmann::json loc = SarifLocation(*file.source, d.labels[i].span, uri);
          loc["id"] = static_cast<int>(i);
          loc["message"] = {{"text", d.labels[i].message}};
          related.push_back(std::move(loc));
        }
        result["relatedLocations"] = std::move(related);
      }
      results.push_back(std::move(result));
    }
  }
  nlohmann::json driver = {{"name", "rewardc"}, {"version", version}, {"rules", rules}};
  return {{"version", "2.1.0"},
          {"runs",
           {{{"tool", {{"driver", driver}}},
             {"columnKind", "unicodeCodePoints"},
             {"artifacts", artifacts},
             {"results", results}}}}};
}

}  // namespace rewardc::compiler
