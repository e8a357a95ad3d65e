// The pieces of a report page: the page itself, headings, paragraphs,
// tables, code blocks, figure grids; and paths and smoothing the sections share.
//
// Consumes: text (escaped here) or HTML the caller escaped. Produces: HTML
// fragments. Internal to report/: the sections use it, report.h is the entry.
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace rewardc::report {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Longest text shown of one file (an answer can be megabytes); the rest is
// left in the file.
inline constexpr size_t kMaxShownText = 40'000;

// The whole document: title, inline style, body (HTML).
std::string Page(const std::string& title, const std::string& body);
// <hN id=...>text</hN>, with extra_html (badges) after the text.
std::string Heading(int level, const std::string& text, const std::string& id = "",
                    const std::string& extra_html = "");
std::string Para(const std::string& text, const std::string& cls = "");
std::string Badge(const std::string& text, const std::string& cls);
// A <pre> block of text, cut at kMaxShownText.
std::string Pre(const std::string& text, const std::string& cls = "");

// A table; cells are HTML (escaped by the caller), numeric columns right-aligned.
struct Table {
  std::vector<std::string> head{};
  std::vector<bool> numeric{};
  std::vector<std::vector<std::string>> rows{};
  std::string Html() const;
};
// Label / value pairs (values are HTML).
std::string KeyValues(const std::vector<std::pair<std::string, std::string>>& items);
// A grid of figures (one column on a phone, up to three at 1200 px).
std::string Plots(const std::vector<std::string>& figures);
// A list of plain-words notes.
std::string Notes(const std::vector<std::string>& notes);

// The folder's own name, also for "runs/x/" and ".".
std::string FolderName(const std::string& dir);
std::string FilePath(const std::string& dir, const char* name);
// A trailing moving average over `window` values, NaN skipped.
std::vector<double> Smooth(const std::vector<double>& v, size_t window);

}  // namespace rewardc::report
