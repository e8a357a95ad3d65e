// Reading the files rewardc writes, for the report.
//
// Consumes: paths of JSON, CSV and text files. Produces: their contents, or
// nothing when a file is missing or malformed; values of the wrong type read
// as missing. No reader throws, whatever the files hold: the report shows
// what it can and says what it could not read.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace rewardc::report {

// A parsed JSON file; a discarded value when it is missing or malformed.
nlohmann::json ReadJson(const std::string& path);

// CSV as RFC 4180 writes it: fields separated by commas, quoted fields with
// doubled quotes inside, CRLF or LF line ends.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  // The index of a column, or -1.
  int Column(const std::string& name) const;
  // The numbers of a column (NaN for empty or non-numeric cells).
  std::vector<double> Numbers(int column) const;
};
Csv ParseCsv(const std::string& text);
std::optional<Csv> ReadCsv(const std::string& path);

// A cell as a number: NaN when empty or not a whole number in text.
double CellNumber(const std::string& cell);

// Values of a JSON object by key, missing (NaN, "", fallback) when absent or
// of another type. j may be any JSON value.
double Num(const nlohmann::json& j, const char* key);
std::string Str(const nlohmann::json& j, const char* key);
int64_t Int(const nlohmann::json& j, const char* key, int64_t fallback = 0);
bool Bool(const nlohmann::json& j, const char* key, bool fallback = false);
// j[key] when j is an object holding it, a null value otherwise.
const nlohmann::json& Get(const nlohmann::json& j, const char* key);
// The numbers of a JSON array (NaN for anything else).
std::vector<double> NumArray(const nlohmann::json& j);

}  // namespace rewardc::report
