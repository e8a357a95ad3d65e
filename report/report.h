// The HTML report of a folder rewardc wrote: one self-contained page.
//
// Consumes: the files of a `design` session (session.json, result.json and
// the round folders), a `train` folder (summary.json, curve.csv), a `tune`
// folder (tune.json, history.csv, tuned.py) or an evaluation written with
// `rewardc eval --out` (eval.json, trials.json, feedback.txt); nothing else,
// so that any such folder, from this run or an older one, can be shown.
// Produces: HTML with inline CSS and SVG plots (report/plot.h), no script
// and no reference to anything outside the page: it opens from disk, offline,
// in any browser, and prints. Every text taken from the files (reward
// source, component, goal and parameter names, feedback, answers) is escaped
// (report/html.h): a reward can put no markup into the page.
//
// What each kind shows:
//   design: per round its kind, success, tokens and times (table and plots,
//     the best round marked); then per round the reward source with its
//     diagnostics underlined where they point, the model's answer, the
//     feedback text, and the round's training, evaluation and tuning
//   train: the summary, the learning curve (episode reward, quick-evaluation
//     success), each reward component per episode over the steps, episode
//     length, and the reward terms at the checkpoints with their notes
//   evaluation: success per goal, the distribution of each goal's robustness
//     over the trials (0 marked), the metrics, and the traces of a few trials
//     against the goals' bounds (one plot per bounded quantity; for the
//     quadcopter also the x-y path with the targets), failing trials dashed
//   tune: the objective per evaluation with the incumbent, each parameter's
//     value over the evaluations, untuned vs tuned held-out success
// The same folder gives the same bytes: nothing depends on the time, the
// machine or the path the folder was given by (only its name is shown).
#pragma once

#include <string>

#include "base/status.h"

namespace rewardc::report {

enum class FolderKind { kNone, kDesign, kTrain, kTune, kEval };

// What a folder holds, by the files in it: session.json (design), tune.json
// (tune), summary.json or curve.csv (train), eval.json (an evaluation).
FolderKind DetectFolder(const std::string& dir);
const char* FolderKindName(FolderKind kind);  // "design session", ...

// The report of dir as an HTML page, or an error when dir is not a folder
// rewardc wrote; files that are missing or unreadable inside a known folder
// are named in the page, not errors.
base::Expected<std::string> RenderReport(const std::string& dir);

// The report's default place: DIR/report.html.
std::string DefaultReportPath(const std::string& dir);

// Renders dir's report and writes it (atomically) to its default place.
base::Status WriteReport(const std::string& dir);

}  // namespace rewardc::report
