// Source text and positions.
//
// A SourceFile owns the text of one input (after UTF-8 validation) and maps
// between code point offsets (what the lexer counts), byte offsets (what a
// rewriter needs) and 1-based line / column pairs (what users read).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace rewardc::compiler {

// A half-open range [begin, end) of code point offsets into a SourceFile.
struct Span {
  uint32_t begin = 0;
  uint32_t end = 0;
  bool empty() const { return begin == end; }
};

// Spans the smallest range covering a and b.
inline Span Join(Span a, Span b) {
  return Span{a.begin < b.begin ? a.begin : b.begin, a.end > b.end ? a.end : b.end};
}

struct LineCol {
  int line = 1;    // 1-based
  int column = 1;  // 1-based, in code points
};

class SourceFile {
 public:
  // name is what diagnostics print ("reward.py", "<stdin>"). text must be
  // valid UTF-8 (see SanitizeUtf8).
  SourceFile(std::string name, std::string text);

  const std::string& name() const { return name_; }
  const std::string& text() const { return text_; }
  // What the parser reads: the text, or (for an LLM answer) the text with
  // everything outside the chosen code block blanked, code point for code point.
  const std::string& code() const { return code_.empty() ? text_ : code_; }
  void set_code(std::string code) { code_ = std::move(code); }
  uint32_t size() const { return static_cast<uint32_t>(cp_to_byte_.size() - 1); }  // code points

  LineCol Position(uint32_t offset) const;
  uint32_t ByteOffset(uint32_t offset) const { return cp_to_byte_[offset]; }
  // Code point offset of the start of a 1-based line.
  uint32_t LineStart(int line) const { return line_starts_[line - 1]; }
  int line_count() const { return static_cast<int>(line_starts_.size()); }
  // The text of a 1-based line, without its line break.
  std::string_view Line(int line) const;
  // The text of a span.
  std::string_view Text(Span span) const;

 private:
  std::string name_;
  std::string text_;
  std::string code_;
  std::vector<uint32_t> cp_to_byte_;   // (code points + 1): byte offset of each code point
  std::vector<uint32_t> line_starts_;  // (lines): code point offset where each line begins
};

// Where the first invalid UTF-8 sequence was found.
struct Utf8Problem {
  size_t byte_offset;
  int line;    // 1-based
  int column;  // 1-based, in code points
};

// Replaces every byte that is not part of a valid UTF-8 sequence by 0x1A
// (keeping byte offsets), and every NUL by 0x1A too; returns the first problem.
std::vector<Utf8Problem> SanitizeUtf8(std::string& text);

// The code point of the UTF-8 sequence at s[*i], moving *i past it; or -1
// when no valid sequence starts there (overlong forms and surrogates are
// invalid), moving *i past that one byte.
int32_t NextCodePoint(std::string_view s, size_t* i);
// Appends the UTF-8 encoding of cp (at most U+10FFFF, not a surrogate).
void AppendUtf8(std::string& out, int32_t cp);

}  // namespace rewardc::compiler
