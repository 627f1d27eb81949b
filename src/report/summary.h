// Summaries over several training runs (seeds of one config, or an
// ablation): each run's Table I average row, whether it meets the paper's
// bar, its training wall time, and the mean and spread (sample standard
// deviation) over the runs. `pathfollow summarize RUN... [--out FILE]`.
//
// Inputs per run (written by `pathfollow train`): RUN/eval/results.json and
// RUN/progress.csv (for the wall time and the number of steps).
#pragma once

#include <string>
#include <vector>

namespace pf {

// The acceptance bar of the paper's Table I, as the project states it:
// 100 % of every path, average cte <= 0.115 m, max cte <= 0.65 m on every
// track, average |dv| <= 0.6 m/s, average of the per-track max |dv| <=
// 2.142 m/s.
struct TableOneBar {
  double avg_cte = 0.115;
  double max_cte_every_track = 0.65;
  double avg_abs_dv = 0.6;
  double avg_max_abs_dv = 2.142;
};

struct RunSummary {
  std::string run;            // the folder as given
  double avg_cte = 0, avg_max_cte = 0, worst_max_cte = 0;
  double avg_abs_dv = 0, avg_max_abs_dv = 0;
  double avg_completion_pct = 0, min_completion_pct = 0;
  int tracks = 0, tracks_completed = 0;
  double wall_s = 0;          // training wall time (last progress row)
  long long total_steps = 0;  // environment steps of the whole training
  // Empty if the run meets the bar, else the first criterion it misses.
  std::string bar_failure;
};

// Reads one run; throws pf::Error naming a missing or malformed file.
// Reads RUN/<eval_dir>/results.json (the test-track evaluation; e.g.
// "eval_last" for the last weights of a run that selected the best) and
// RUN/progress.csv.
RunSummary SummarizeRun(const std::string& run_dir, const TableOneBar& bar = {},
                        const std::string& eval_dir = "eval");

// Markdown: one row per run, then mean and standard deviation rows.
std::string SummaryMarkdown(const std::vector<RunSummary>& runs);
std::string SummaryJson(const std::vector<RunSummary>& runs);

// ---- groups of runs: the settings of a sweep (docs/sweeps.md) ----

// The runs of one setting, e.g. its seeds.
struct RunGroup {
  std::string name;
  std::vector<std::string> run_dirs;
  std::vector<std::string> labels;  // the runs' names in the tables (same length as run_dirs)
};

struct GroupSummary {
  std::string name;
  std::vector<RunSummary> runs;  // run = the label
};

std::vector<GroupSummary> SummarizeGroups(const std::vector<RunGroup>& groups, const TableOneBar& bar = {},
                                          const std::string& eval_dir = "eval");

// Per group: the table of SummaryMarkdown and below it the 95 % bootstrap
// confidence interval of the mean, the interquartile mean and its interval
// (report/seed_stats.h), and the share of runs meeting the bar.
std::string GroupSummaryMarkdown(const std::vector<GroupSummary>& groups);
std::string GroupSummaryJson(const std::vector<GroupSummary>& groups);

// Training curves of each group over its runs' progress.csv: per block of
// episodes the mean over the runs with a 95 % bootstrap band; one SVG per
// metric, as (file name, content) pairs: curve_completion.svg,
// curve_cte.svg, curve_abs_dv.svg, curve_reward.svg.
std::vector<std::pair<std::string, std::string>> GroupCurveFigures(const std::vector<RunGroup>& groups);

}  // namespace pf
