#include "report/data.h"

#include "base/files.h"

#include <charconv>
#include <cmath>

namespace rewardc::report {

nlohmann::json ReadJson(const std::string& path) {
  const base::Expected<std::string> text = base::ReadFile(path);
  if (!text) return nlohmann::json::value_t::discarded;
  return nlohmann::json::parse(*text, nullptr, /*allow_exceptions=*/false);
}

int Csv::Column(const std::string& name) const {
  for (size_t i = 0; i < header.size(); ++i) {
    if (header[i] == name) return static_cast<int>(i);
  }
  return -1;
}

std::vector<double> Csv::Numbers(int column) const {
  std::vector<double> out;
  out.reserve(rows.size());
  for (const std::vector<std::string>& row : rows) {
    out.push_back(column >= 0 && static_cast<size_t>(column) < row.size() ? CellNumber(row[column])
                                                                          : std::nan(""));
  }
  return out;
}

Csv ParseCsv(const std::string& text) {
  std::vector<std::vector<std::string>> lines;
  std::vector<std::string> row;
  std::string field;
  bool quoted = false, any = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
      continue;
    }
    if (c == '"') {
      quoted = true;
      any = true;
    } else if (c == ',') {
      row.push_back(std::move(field));
      field.clear();
      any = true;
    } else if (c == '\n' || c == '\r') {
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      if (any || !field.empty()) {
        row.push_back(std::move(field));
        lines.push_back(std::move(row));
      }
      row.clear();
      field.clear();
      any = false;
    } else {
      field += c;
      any = true;
    }
  }
  if (any || !field.empty()) {
    row.push_back(std::move(field));
    lines.push_back(std::move(row));
  }
  Csv csv;
  if (lines.empty()) return csv;
  csv.header = std::move(lines[0]);
  csv.rows.assign(std::make_move_iterator(lines.begin() + 1), std::make_move_iterator(lines.end()));
  return csv;
}

std::optional<Csv> ReadCsv(const std::string& path) {
  const base::Expected<std::string> text = base::ReadFile(path);
  if (!text) return std::nullopt;
  return ParseCsv(*text);
}

double CellNumber(const std::string& cell) {
  double x = 0.0;
  const char* begin = cell.data();
  const char* end = cell.data() + cell.size();
  if (begin != end && *begin == '+') ++begin;
  const auto [at, ec] = std::from_chars(begin, end, x);
  if (ec != std::errc() || at != end || begin == end) return std::nan("");
  return x;
}

const nlohmann::json& Get(const nlohmann::json& j, const char* key) {
  static const nlohmann::json kNull;
  if (!j.is_object()) return kNull;
  const auto it = j.find(key);
  return it == j.end() ? kNull : *it;
}

double Num(const nlohmann::json& j, const char* key) {
  const nlohmann::json& v = Get(j, key);
  return v.is_number() ? v.get<double>() : std::nan("");
}

std::string Str(const nlohmann::json& j, const char* key) {
  const nlohmann::json& v = Get(j, key);
  return v.is_string() ? v.get<std::string>() : std::string();
}

int64_t Int(const nlohmann::json& j, const char* key, int64_t fallback) {
  const nlohmann::json& v = Get(j, key);
  if (v.is_number_integer()) return v.get<int64_t>();
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (std::isfinite(d) && std::abs(d) < 9e18) return static_cast<int64_t>(d);
  }
  return fallback;
}

bool Bool(const nlohmann::json& j, const char* key, bool fallback) {
  const nlohmann::json& v = Get(j, key);
  return v.is_boolean() ? v.get<bool>() : fallback;
}

std::vector<double> NumArray(const nlohmann::json& j) {
  std::vector<double> out;
  if (!j.is_array()) return out;
  out.reserve(j.size());
  for (const nlohmann::json& v : j) out.push_back(v.is_number() ? v.get<double>() : std::nan(""));
  return out;
}

}  // namespace rewardc::report
