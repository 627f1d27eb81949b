// `pathfollow report DIR`: a self-contained DIR/report.html for any output
// folder of pathfollow, its figures also written as DIR/figures/*.svg:
//   a training run (progress.csv): training curves as the paper's Figure 3,
//     the validation during training, Table I of RUN/eval beside the
//     paper's, one test track as Figure 4, and RUN/compare and
//     RUN/robustness if present;
//   an evaluation (results.json): Table I, one track, what was evaluated;
//   a comparison (comparison.json / comparison.md): the table and all
//     controllers on one track, with their cte along the path;
//   a robustness study (robustness.json): its table and figures.
// Every page ends with the folder's config.toml. All of it is built in
// memory first: a missing or malformed input is an error and nothing is
// written.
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

// Writes DIR/report.html and DIR/figures/*.svg; returns the report's path.
// Throws pf::Error naming a missing or malformed input file (and then
// writes nothing).
std::string WriteReport(const ReportOptions& opts);

}  // namespace pf
