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

#include "eval/paper_table1.h"

namespace pf {

struct ReportOptions {
  std::string run_dir;
  int figure_track = 6;        // which test track to show (the paper shows 6)
  int smoothing_window = 50;   // episodes, for the training curves
};

// Writes RUN/report.html and RUN/figures/*.svg; returns the report's path.
// Throws pf::Error naming a missing or malformed input file.
std::string WriteReport(const ReportOptions& opts);

}  // namespace pf
