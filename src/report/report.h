// `pathfollow report RUN`: a self-contained report.html for a training run,
// with the figures of the paper (training curves as Figure 3, one test track
// as Figure 4) also written as SVG files under RUN/figures/, the results
// table next to the paper's Table I, and the run's config.
//
// Inputs (all written by `pathfollow train`): RUN/progress.csv,
// RUN/config.toml, RUN/eval/results.json and the eval's track logs. If
// RUN/compare/comparison.md exists (from `pathfollow compare`), it is
// included too.
#pragma once

#include <string>
#include <vector>

namespace pf {

// The paper's Table I (Hess & Ljungbergh), per track and the average row:
// avg cte, max cte, avg |dv|, max |dv|, % of path.
struct PaperRow {
  double avg_cte, max_cte, avg_dv, max_dv, pct;
};
const std::vector<PaperRow>& PaperTable1();
PaperRow PaperTable1Average();

struct ReportOptions {
  std::string run_dir;
  int figure_track = 6;        // which test track to show (the paper shows 6)
  int smoothing_window = 50;   // episodes, for the training curves
};

// Writes RUN/report.html and RUN/figures/*.svg; returns the report's path.
// Throws pf::Error naming a missing or malformed input file.
std::string WriteReport(const ReportOptions& opts);

}  // namespace pf
