// CSV cells as RFC 4180 writes them, for every CSV file rewardc writes
// (learning curves, tuning histories).
//
// Consumes: cell text (column names carry reward component names, which
// come from reward text and may hold commas, quotes or any printable
// character). Produces: the cell as it goes into the file: unchanged when
// it needs no quoting, otherwise in double quotes with each quote doubled,
// so every CSV reader (Python's csv module, pandas, spreadsheets) reads the
// name back intact and the file keeps one line per row.
#pragma once

#include <string>
#include <string_view>

namespace rewardc::base {

inline std::string CsvField(std::string_view text) {
  // Leading or trailing spaces are quoted too: some readers trim them.
  const bool quote = text.find_first_of(",\"\r\n") != std::string_view::npos ||
                     (!text.empty() && (text.front() == ' ' || text.back() == ' '));
  if (!quote) return std::string(text);
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace rewardc::base
