#include "report/report.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "base/files.h"
#include "report/data.h"
#include "report/html.h"
#include "report/page.h"
#include "report/plot.h"
#include "report/sections.h"

namespace rewardc::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string TrainBody(const std::string& dir) {
  const json summary = ReadJson(FilePath(dir, "summary.json"));
  std::string out = Heading(1, "Training: " + Str(summary, "task"));
  out += Para("Folder " + FolderName(dir) + " · reward " + Str(summary, "reward") + " · seed " +
                  std::to_string(Int(summary, "seed")),
              "sub");
  out += Heading(2, "Training", "training");
  out += TrainingSection(dir, 3);
  if (const base::Expected<std::string> reward = base::ReadFile(FilePath(dir, "reward.py"))) {
    out += "<details><summary>The reward trained with (reward.py)</summary>\n" + Pre(*reward) +
           "</details>\n";
  }
  out += Heading(2, "Evaluation", "evaluation");
  if (fs::exists(fs::path(dir) / "eval.json")) {
    out += EvaluationSection(dir, 3);
  } else {
    const std::string task = Str(summary, "task").empty() ? "TASK" : Str(summary, "task");
    out += Para("No evaluation in this folder yet. `rewardc eval --task " + task + " --policy " +
                    FolderName(dir) + "/policy.bin --out " + FolderName(dir) +
                    "` evaluates the policy and adds its results to this report.",
                "note");
  }
  if (const base::Expected<std::string> feedback = base::ReadFile(FilePath(dir, "feedback.txt"))) {
    out += Heading(3, "Feedback text");
    out += Pre(*feedback, "fb");
  }
  return out;
}

std::string EvalBody(const std::string& dir) {
  const json eval = ReadJson(FilePath(dir, "eval.json"));
  std::string out = Heading(1, "Evaluation: " + Str(eval, "task"));
  out += Para("Folder " + FolderName(dir), "sub");
  out += Heading(2, "Evaluation", "evaluation");
  out += EvaluationSection(dir, 3);
  if (const base::Expected<std::string> feedback = base::ReadFile(FilePath(dir, "feedback.txt"))) {
    out += Heading(3, "Feedback text");
    out += Pre(*feedback, "fb");
  }
  return out;
}

std::string TuneBody(const std::string& dir) {
  const json tune = ReadJson(FilePath(dir, "tune.json"));
  std::string out = Heading(1, "Tuning: " + Str(tune, "task"));
  out += Para("Folder " + FolderName(dir) + " · reward " + Str(tune, "reward"), "sub");
  out += Heading(2, "Tuning", "tuning");
  out += TuningSection(dir, 3);
  return out;
}

}  // namespace

FolderKind DetectFolder(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return FolderKind::kNone;
  const auto has = [&](const char* name) { return fs::exists(fs::path(dir) / name, ec); };
  if (has("session.json")) return FolderKind::kDesign;
  if (has("tune.json")) return FolderKind::kTune;
  if (has("summary.json") || has("curve.csv")) return FolderKind::kTrain;
  if (has("eval.json")) return FolderKind::kEval;
  return FolderKind::kNone;
}

const char* FolderKindName(FolderKind kind) {
  switch (kind) {
    case FolderKind::kDesign: return "design session";
    case FolderKind::kTrain: return "training";
    case FolderKind::kTune: return "tuning";
    case FolderKind::kEval: return "evaluation";
    case FolderKind::kNone: break;
  }
  return "none";
}

std::string DefaultReportPath(const std::string& dir) {
  return (fs::path(dir) / "report.html").string();
}

base::Status WriteReport(const std::string& dir) {
  base::Expected<std::string> html = RenderReport(dir);
  if (!html) return html.status();
  return base::WriteFileAtomic(DefaultReportPath(dir), *html);
}

base::Expected<std::string> RenderReport(const std::string& dir) {
  const FolderKind kind = DetectFolder(dir);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return base::Unexpected(fmt::format("`{}` is not a folder", dir));
  if (kind == FolderKind::kNone) {
    return base::Unexpected(fmt::format(
        "`{}` holds nothing rewardc wrote (no session.json, tune.json, summary.json, curve.csv "
        "or eval.json)",
        dir));
  }
  std::string body{};
  try {
    switch (kind) {
      case FolderKind::kDesign: body = DesignBody(dir); break;
      case FolderKind::kTrain: body = TrainBody(dir); break;
      case FolderKind::kTune: body = TuneBody(dir); break;
      case FolderKind::kEval: body = EvalBody(dir); break;
      case FolderKind::kNone: break;
    }
  } catch (const std::exception& e) {  // a reader that should not throw did
    return base::Unexpected(fmt::format("cannot render the report of `{}`: {}", dir, e.what()));
  }
  const std::string title =
      fmt::format("rewardc report: {} {}", FolderKindName(kind), FolderName(dir));
  return Page(title, body);
}

}  // namespace rewardc::report
