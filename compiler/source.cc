#include "compiler/source.h"

#include <algorithm>
#include <utility>

namespace rewardc::compiler {
namespace {

// Length of the UTF-8 sequence starting at s[i], or 0 if it is invalid.
size_t Utf8Length(const std::string& s, size_t i) {
  size_t next = i;
  return NextCodePoint(s, &next) < 0 ? 0 : next - i;
}

}  // namespace

int32_t NextCodePoint(std::string_view s, size_t* i) {
  const auto byte = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char b0 = byte(*i);
  int len = 0;
  int32_t cp = 0;
  if (b0 < 0x80) {
    ++*i;
    return b0;
  } else if (b0 >= 0xC2 && b0 <= 0xDF) {
    len = 2;
    cp = b0 & 0x1F;
  } else if (b0 >= 0xE0 && b0 <= 0xEF) {
    len = 3;
    cp = b0 & 0x0F;
  } else if (b0 >= 0xF0 && b0 <= 0xF4) {
    len = 4;
    cp = b0 & 0x07;
  } else {
    ++*i;
    return -1;
  }
  if (*i + len > s.size()) {
    ++*i;
    return -1;
  }
  for (int k = 1; k < len; ++k) {
    const unsigned char b = byte(*i + k);
    if ((b & 0xC0) != 0x80) {
      ++*i;
      return -1;
    }
    cp = (cp << 6) | (b & 0x3F);
  }
  // overlong forms, surrogates and values past U+10FFFF are not UTF-8
  const int32_t min[] = {0, 0, 0x80, 0x800, 0x10000};
  if (cp < min[len] || (cp >= 0xD800 && cp <= 0xDFFF) || cp > 0x10FFFF) {
    ++*i;
    return -1;
  }
  *i += len;
  return cp;
}

void AppendUtf8(std::string& out, int32_t cp) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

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
