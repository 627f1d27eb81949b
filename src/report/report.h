// `pathfollow report DIR`: a self-contained DIR/report.html for any output
// folder of pathfollow, its figures also written as DIR/figures/*.svg:
//   a training run (progress.csv): training curves as the paper's Figure 3,
//     the validation during training, Table I of RUN/eval beside the
//     paper's, one test track as Figure 4, and RUN/compare and
//     RUN/robustness if present;
//   an evaluation (results.json): Table I, one track, what was evaluated;
//   a comparison (comparison.json / comparison.md): the table and all
//     controllers on one track, with their cte along the path;
//   a robustness study (robustness.json): its table and figures;
//   an operating-domain map (domain.md): the domain per controller and the
//     heat maps;
//   a falsification (falsify.json): what the search found against random
//     tracks, its episodes over the searched box, the worst track driven.
// Each page opens with a verdict where one applies (completion, the average
// cte and |dv| against the paper's Table I on its test tracks and against
// the best classical controller of a compare folder). Every page ends with
// the folder's config.toml: the settings that differ from the defaults,
// then the whole file folded. All of it is built in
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
  // The page to write; its figures go to figures/ beside it. Empty:
  // DIR/report.html and DIR/figures/, refused (pf::Error saying to pass
  // --out) when DIR holds files tracked by git, such as the shipped
  // models/default.
  std::string out_file;
};

// Writes DIR/report.html (or opts.out_file) and the figures; returns the
// report's path.
// Throws pf::Error naming a missing or malformed input file (and then
// writes nothing).
std::string WriteReport(const ReportOptions& opts);

}  // namespace pf
