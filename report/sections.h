// The sections of a report, one file each: training (training.cc),
// evaluation (evaluation.cc), tuning (tuning.cc), and the design session's
// rounds (design.cc), which show the three for each round.
//
// Consumes: a folder's files. Produces: HTML (report/page.h pieces, plots of
// report/plot.h). Internal to report/; report.h is the entry point.
#pragma once

#include <string>

namespace rewardc::report {

// The training of a folder (summary.json, curve.csv); headings inside at `level`.
std::string TrainingSection(const std::string& folder, int level);
// Its evaluation (eval.json, trials.json).
std::string EvaluationSection(const std::string& folder, int level);
// Its tuning (tune.json, history.csv, tuned.py).
std::string TuningSection(const std::string& folder, int level);
// A whole design session: overview, per-round table and plots, every round.
std::string DesignBody(const std::string& dir);

}  // namespace rewardc::report
