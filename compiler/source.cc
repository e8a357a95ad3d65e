#include "compiler/source.h"

#include <algorithm>
#include <utility>

namespace rewardc::compiler {
namespace {

// Length of the UTF-8 sequence starting at s[i], or 0 if it is invalid.
size_t Utf8Length(const std::string& s, size_t i) {
  const auto c = static_cast<unsigned char>(s[i]);
  size_t len = 0;
  uint32_t min = 0;
  if (c < 0x80) return 1;
  if ((c & 0xE0) == 0xC0) {
    len = 2;
    min = 0x80;
  } else if ((c & 0xF0) == 0xE0) {
    len = 3;
    min = 0x800;
  } else if ((c & 0xF8) == 0xF0) {
    len = 4;
    min = 0x10000;
  } else {
    return 0;
  }
  if (i + len > s.size()) return 0;
  uint32_t cp = c & (0x7F >> len);
  for (size_t k = 1; k < len; ++k) {
    const auto d = static_cast<unsigned char>(s[i + k]);
    if ((d & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (d & 0x3F);
  }
  if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  return len;
}

}  // namespace

std::vector<Utf8Problem> SanitizeUtf8(std::string& text) {
  std::vector<Utf8Problem> problems;
  int line = 1;
  int column = 1;
  for (size_t i = 0; i < text.size();) {
    size_t len = Utf8Length(text, i);
    if (len == 0 || text[i] == '\0') {
      if (problems.empty() || problems.back().line != line) problems.push_back({i, line, column});
      text[i] = '\x1A';
      len = 1;
    }
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
    i += len;
  }
  return problems;
}

SourceFile::SourceFile(std::string name, std::string text)
    : name_(std::move(name)), text_(std::move(text)) {
  cp_to_byte_.reserve(text_.size() + 1);
  line_starts_.push_back(0);
  for (size_t i = 0; i < text_.size(); ++i) {
    const auto c = static_cast<unsigned char>(text_[i]);
    if ((c & 0xC0) == 0x80) continue;  // continuation byte
    cp_to_byte_.push_back(static_cast<uint32_t>(i));
    if (c == '\n') line_starts_.push_back(static_cast<uint32_t>(cp_to_byte_.size()));
  }
  cp_to_byte_.push_back(static_cast<uint32_t>(text_.size()));
}

LineCol SourceFile::Position(uint32_t offset) const {
  offset = std::min(offset, size());
  auto it = std::upper_bound(line_starts_.begin(), line_starts_.end(), offset);
  const int line = static_cast<int>(it - line_starts_.begin());
  return LineCol{line, static_cast<int>(offset - line_starts_[line - 1]) + 1};
}

std::string_view SourceFile::Line(int line) const {
  const uint32_t begin = cp_to_byte_[line_starts_[line - 1]];
  uint32_t end = line < line_count() ? cp_to_byte_[line_starts_[line]] : text_.size();
  std::string_view v(text_.data() + begin, end - begin);
  while (!v.empty() && (v.back() == '\n' || v.back() == '\r')) v.remove_suffix(1);
  return v;
}

std::string_view SourceFile::Text(Span span) const {
  const uint32_t b = ByteOffset(std::min(span.begin, size()));
  const uint32_t e = ByteOffset(std::min(span.end, size()));
  return std::string_view(text_.data() + b, e - b);
}

}  // namespace rewardc::compiler
