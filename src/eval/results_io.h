// Writes an evaluation's results: results.json (machine-readable), results.md
// (the paper's Table I layout), results.csv, and per track the driven log
// track_NN.csv and its waypoints track_NN_path.csv. Numbers are printed with
// a fixed format, so the same run twice gives byte-identical files; compute
// times (which vary run to run) go to timing.json only.
#pragma once

#include <string>
#include <vector>

#include "eval/evaluate.h"

namespace pf {

std::string ResultsJson(const EvalResult& r);
std::string ResultsMarkdown(const EvalResult& r);
std::string ResultsCsv(const EvalResult& r);  // one row per track (no average row)
std::string TrackLogCsv(const TrackResult& t);
std::string TimingJson(const EvalResult& r);

// One table over several evaluations on the same tracks: the average row of
// each, the number of tracks completed, and the compute time per control step.
// The table is built once from its rows (ComparisonTable) and rendered as
// Markdown here (comparison.md) and as HTML by the report, which reads the
// rows back from comparison.json.
struct ComparisonRow {
  std::string controller;
  int tracks = 0, completed = 0;
  TrackMetrics average;  // seed and end_reason unused
  double worst_max_cte = 0.0;
  double act_ms_median = 0.0, act_ms_max = 0.0;
  bool supervised = false;  // driven under the shield: the two columns below
  double fallback_pct = 0.0;
  int handovers = 0;
};
ComparisonRow ComparisonRowOf(const EvalResult& r);
// The rows of a comparison.json; pf::Error naming `where` and the entry.
std::vector<ComparisonRow> ParseComparisonRows(const std::string& json, const std::string& where);

// A table of text cells; the first column is left-aligned, the others right.
struct TextTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};
TextTable ComparisonTable(const std::vector<ComparisonRow>& rows);
std::string MarkdownTable(const TextTable& t);  // '|' in a cell is written \|

std::string ComparisonMarkdown(const std::vector<EvalResult>& results);
std::string ComparisonJson(const std::vector<EvalResult>& results);
// Long format for pandas: one row per controller and track.
std::string ComparisonCsv(const std::vector<EvalResult>& results);

// Writes all of the above into `dir` (created if needed), atomically per
// file, results.json last: a folder holds a complete result exactly when it
// holds results.json (comparison.json for a compare, robustness.json for a
// robustness study).
void WriteEvalResults(const EvalResult& r, const std::string& dir);

// Before a folder is written again: removes what an earlier eval left there,
// results.json first (so that the folder is not a complete result until the
// new one is), then its other result files and every track log (a run over
// fewer tracks must not keep the earlier run's logs). Other files stay.
void ClearEvalResults(const std::string& dir);

// The same for a compare folder: comparison.json first, the comparison
// files, and each controller's eval folder in it (removed if then empty).
void ClearComparison(const std::string& dir);

}  // namespace pf
