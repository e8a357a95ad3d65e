#include "compiler/extract.h"

#include <string>
#include <vector>

namespace rewardc::compiler {
namespace {

struct Block {
  int first_line;  // 1-based, the line after the opening fence
  int last_line;   // the line before the closing fence (inclusive)
  std::string lang;
  bool has_def = false;
};

std::string Trim(std::string_view s) {
  size_t b = 0;
  size_t e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r')) --e;
  return std::string(s.substr(b, e - b));
}

bool IsFence(const std::string& t, std::string* lang) {
  if (t.rfind("```", 0) != 0 && t.rfind("~~~", 0) != 0) return false;
  size_t i = 3;
  while (i < t.size() && t[i] == t[0]) ++i;
  *lang = Trim(std::string_view(t).substr(i));
  return true;
}

}  // namespace

bool ExtractCode(SourceFile& source, DiagnosticSink& sink) {
  std::vector<Block> blocks;
  bool in_block = false;
  Block current{};
  bool any_fence = false;
  bool looks_like_code = false;
  for (int line = 1; line <= source.line_count(); ++line) {
    const std::string t = Trim(source.Line(line));
    std::string lang;
    if (IsFence(t, &lang)) {
      any_fence = true;
      if (!in_block) {
        current = Block{line + 1, line, lang, false};
        in_block = true;
      } else {
        current.last_line = line - 1;
        blocks.push_back(current);
        in_block = false;
      }
      continue;
    }
    const bool code_line = t.rfind("def ", 0) == 0 || t.rfind("return", 0) == 0 || t.rfind("import ", 0) == 0;
    looks_like_code = looks_like_code || code_line;
    if (in_block && t.rfind("def ", 0) == 0) current.has_def = true;
  }
  if (in_block) {  // an answer cut off inside its code block: take what is there
    current.last_line = source.line_count();
    blocks.push_back(current);
  }
  if (!any_fence) {
    if (looks_like_code || source.text().find('(') != std::string::npos) return true;
    Diagnostic& d = sink.Emit(Code::E0016, Span{0, 0}, "the input contains no reward code");
    d.notes.push_back("it has no ```python code block and no function definition");
    return false;
  }
  std::vector<const Block*> candidates;
  for (const Block& b : blocks) {
    const bool python = b.lang.empty() || b.lang == "python" || b.lang == "py" || b.lang == "python3";
    if (python && b.has_def) candidates.push_back(&b);
  }
  if (candidates.empty()) {
    Diagnostic& d = sink.Emit(Code::E0016, Span{0, 0}, "the answer has no Python code block with a function definition");
    d.notes.push_back("put the reward function in a ```python fenced block");
    return false;
  }
  if (candidates.size() > 1) {
    const Block& first = *candidates[0];
    const uint32_t at = source.LineStart(first.first_line);
    Diagnostic& d = sink.Emit(Code::E0017, Span{at, at},
                              "the answer has " + std::to_string(candidates.size()) +
                                  " code blocks with a function definition; the reward must be one of them");
    for (size_t i = 1; i < candidates.size(); ++i) {
      const uint32_t b = source.LineStart(candidates[i]->first_line);
      d.labels.push_back(Label{Span{b, b}, "another candidate starts here"});
    }
    d.helps.push_back("keep exactly one ```python block with the reward function");
    return false;
  }
  // blank everything outside the block, one space per code point, keeping line breaks
  const Block& b = *candidates[0];
  std::string code;
  code.reserve(source.text().size());
  int line = 1;
  for (char ch : source.text()) {
    const auto c = static_cast<unsigned char>(ch);
    const bool inside = line >= b.first_line && line <= b.last_line;
    if (inside || ch == '\n' || ch == '\r') {
      code += ch;
    } else if ((c & 0xC0) != 0x80) {
      code += ' ';
    }
    if (ch == '\n') ++line;
  }
  source.set_code(std::move(code));
  return true;
}

}  // namespace rewardc::compiler
