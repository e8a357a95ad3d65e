#include "report/page.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string_view>

#include <fmt/format.h>

#include "report/html.h"

namespace rewardc::report {
namespace {

namespace fs = std::filesystem;

// The style of every page: system fonts, a 1200 px column, plots in a grid
// that falls to one column on a phone, right-aligned numbers.
constexpr std::string_view kCss = R"(
:root{color-scheme:light}
body{margin:0;font:15px/1.45 system-ui,-apple-system,"Segoe UI",Roboto,"Helvetica Neue",Arial,sans-serif;color:#1a1a1a;background:#fff}
main{max-width:1200px;margin:0 auto;padding:16px 20px 48px}
h1{font-size:1.55em;margin:.2em 0 .1em}
h2{font-size:1.3em;margin:1.8em 0 .5em;border-bottom:2px solid #ddd;padding-bottom:.15em}
h3{font-size:1.12em;margin:1.3em 0 .4em}
h4{font-size:1em;margin:1em 0 .3em}
p{margin:.4em 0}
.sub{color:#555;margin:0 0 1em}
.plots{display:grid;grid-template-columns:repeat(auto-fill,minmax(min(100%,360px),1fr));gap:14px 22px;margin:8px 0 16px}
figure.plot{margin:0;min-width:0}
figure.plot figcaption{font-weight:600;font-size:14px;margin-bottom:2px}
figure.plot>svg{width:100%;height:auto;display:block}
svg text{font-family:inherit}
.tk{font-size:11px;fill:#444}.al{font-size:12px;fill:#222}.rl{font-size:11px;fill:#222}.bn{font-size:11px;font-weight:600;fill:#111}
.grid{stroke:#e8e8e8;stroke-width:1;fill:none}.ax{stroke:#555;stroke-width:1;fill:none}.band{fill:#009E73;fill-opacity:.14}
.legend{font-size:13px;display:flex;flex-wrap:wrap;gap:2px 14px;margin-top:2px}
.legend span{display:inline-flex;align-items:center;gap:4px}
.legend .sw{width:22px;height:10px;flex:none;display:inline-block}
.note{font-size:13px;color:#555;margin:2px 0}
.notes li{margin:.2em 0}
.scroll{overflow-x:auto;max-width:100%}
table{border-collapse:collapse;font-size:14px;margin:6px 0 12px}
th,td{padding:3px 10px;border-bottom:1px solid #e3e3e3;text-align:left;vertical-align:top}
th{background:#f4f4f4;font-weight:600}
td.n,th.n{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
table.kv th{background:none;font-weight:normal;color:#555}
pre.fb{white-space:pre-wrap}
pre{background:#f7f7f7;border:1px solid #e3e3e3;padding:8px 10px;overflow-x:auto;font:13px/1.45 ui-monospace,SFMono-Regular,Menlo,Consolas,"DejaVu Sans Mono",monospace;margin:6px 0 12px}
.ln{display:inline-block;min-width:2.6em;color:#999;text-align:right;padding-right:1em;user-select:none}
.u-error{text-decoration:underline wavy #D55E00;text-decoration-skip-ink:none;text-underline-offset:3px;background:#fbe3d6}
.u-warning{text-decoration:underline wavy #E69F00;text-decoration-skip-ink:none;text-underline-offset:3px;background:#fcf0d2}
sup.dn{font-size:10px;font-weight:600;color:#A04000}
.diags li{margin:.25em 0}.diags .error{color:#A04000;font-weight:600}.diags .warning{color:#8a6100;font-weight:600}
.badge{display:inline-block;padding:0 7px;border-radius:3px;font-size:12px;font-weight:600;vertical-align:2px;margin-left:6px}
.good{background:#cfeee2;color:#00513b}.bad{background:#fbe0d1;color:#7a2e00}.best{background:#0072B2;color:#fff}.gray{background:#eee;color:#333}
nav.toc{font-size:14px;line-height:1.9}nav.toc a{margin-right:12px;white-space:nowrap}
a{color:#0061a0}
details{margin:6px 0}summary{cursor:pointer;color:#0061a0}
section.round{border-top:1px solid #ccc;margin-top:2em}
@media (max-width:640px){main{padding:10px 10px 32px}body{font-size:14px}th,td{padding:3px 6px}h2{font-size:1.2em}}
@media print{section.round{break-before:page}details{display:block}}
)";

}  // namespace

std::string Page(const std::string& title, const std::string& body) {
  std::string out =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  out += "<title>" + Escape(title) + "</title>\n<style>" + std::string(kCss) + "</style>\n";
  out += "</head>\n<body>\n<main>\n" + body + "</main>\n</body>\n</html>\n";
  return out;
}

std::string Heading(int level, const std::string& text, const std::string& id,
                    const std::string& extra_html) {
  const std::string attr = id.empty() ? "" : " id=\"" + Escape(id) + "\"";
  return fmt::format("<h{}{}>{}{}{}</h{}>\n", level, attr, Escape(text),
                     extra_html.empty() ? "" : " ", extra_html, level);
}

std::string Para(const std::string& text, const std::string& cls) {
  return (cls.empty() ? "<p>" : "<p class=\"" + cls + "\">") + Escape(text) + "</p>\n";
}

std::string Badge(const std::string& text, const std::string& cls) {
  return "<span class=\"badge " + cls + "\">" + Escape(text) + "</span>";
}

std::string Pre(const std::string& text, const std::string& cls) {
  std::string shown = text;
  std::string tail{};
  if (shown.size() > kMaxShownText) {
    tail = fmt::format("\n… ({} more bytes in the file)", shown.size() - kMaxShownText);
    shown.resize(kMaxShownText);
  }
  return (cls.empty() ? "<pre>" : "<pre class=\"" + cls + "\">") + Escape(shown) + Escape(tail) +
         "</pre>\n";
}

std::string Table::Html() const {
  std::string out = "<div class=\"scroll\"><table>\n<thead><tr>";
  for (size_t i = 0; i < head.size(); ++i) {
    out += (i < numeric.size() && numeric[i]) ? "<th class=\"n\">" : "<th>";
    out += head[i] + "</th>";
  }
  out += "</tr></thead>\n<tbody>\n";
  for (const std::vector<std::string>& row : rows) {
    out += "<tr>";
    for (size_t i = 0; i < row.size(); ++i) {
      out += (i < numeric.size() && numeric[i]) ? "<td class=\"n\">" : "<td>";
      out += row[i] + "</td>";
    }
    out += "</tr>\n";
  }
  return out + "</tbody></table></div>\n";
}

std::string KeyValues(const std::vector<std::pair<std::string, std::string>>& items) {
  std::string out = "<div class=\"scroll\"><table class=\"kv\"><tbody>\n";
  for (const auto& [key, value] : items) {
    out += "<tr><th>" + Escape(key) + "</th><td class=\"n\">" + value + "</td></tr>\n";
  }
  return out + "</tbody></table></div>\n";
}

std::string Plots(const std::vector<std::string>& figures) {
  if (figures.empty()) return "";
  std::string out = "<div class=\"plots\">\n";
  for (const std::string& f : figures) out += f;
  return out + "</div>\n";
}

std::string Notes(const std::vector<std::string>& notes) {
  if (notes.empty()) return "";
  std::string out = "<ul class=\"notes\">\n";
  for (const std::string& n : notes) out += "<li>" + Escape(n) + "</li>\n";
  return out + "</ul>\n";
}

std::string FolderName(const std::string& dir) {
  fs::path p(dir);
  if (p.filename().empty()) p = p.parent_path();
  return p.filename().string();
}

std::string FilePath(const std::string& dir, const char* name) {
  return (fs::path(dir) / name).string();
}

std::vector<double> Smooth(const std::vector<double>& v, size_t window) {
  std::vector<double> out(v.size(), kNaN);
  double sum = 0.0;
  size_t count = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    if (std::isfinite(v[i])) {
      sum += v[i];
      ++count;
    }
    if (i >= window && std::isfinite(v[i - window])) {
      sum -= v[i - window];
      --count;
    }
    if (count > 0 && std::isfinite(v[i])) out[i] = sum / static_cast<double>(count);
  }
  return out;
}

// The component names of a summary, in the program's order when recorded.

}  // namespace rewardc::report
