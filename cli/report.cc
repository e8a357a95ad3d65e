// `rewardc report DIR [--out FILE]`: the HTML report of a folder rewardc
// wrote (report/report.h); and the report that train, tune and eval --out
// write into their folders.
#include <filesystem>
#include <iostream>
#include <string>

#include <fmt/format.h>

#include "base/files.h"
#include "cli/commands.h"
#include "cli/io.h"
#include "report/report.h"

namespace rewardc::cli {
namespace {

struct ReportArgs {
  std::string dir;
  std::string out;  // default: DIR/report.html
};

int RunReport(const ReportArgs& a) {
  const base::Expected<std::string> rendered = report::RenderReport(a.dir);
  if (!rendered) {
    std::cerr << "rewardc: " << rendered.error() << "\n";
    return kExitUsage;
  }
  const std::string& html = *rendered;
  const std::string out = a.out.empty() ? report::DefaultReportPath(a.dir) : a.out;
  if (out == "-") {
    std::cout << html;
    return kExitOk;
  }
  if (const base::Status written = base::WriteFileAtomic(out, html); !written.ok()) {
    std::cerr << "rewardc: " << written.message() << "\n";
    return kExitUsage;
  }
  std::cout << fmt::format("wrote {} ({} report, {:.0f} KB); open it in a browser\n", out,
                           report::FolderKindName(report::DetectFolder(a.dir)),
                           static_cast<double>(html.size()) / 1024.0);
  return kExitOk;
}

}  // namespace

void AddReport(CLI::App& app, Runner* run) {
  auto a = std::make_shared<ReportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "report",
      "write an HTML report (plots, tables, no scripts, nothing fetched) of a design session, "
      "train, tune or eval --out folder");
  cmd->add_option("dir", a->dir, "the folder rewardc wrote")->required();
  cmd->add_option("--out,-o", a->out,
                  "the HTML file to write (default: DIR/report.html; - for stdout)");
  cmd->callback([a, run] { *run = [a] { return RunReport(*a); }; });
}

}  // namespace rewardc::cli
