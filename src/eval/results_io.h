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
std::string ComparisonMarkdown(const std::vector<EvalResult>& results);
std::string ComparisonJson(const std::vector<EvalResult>& results);
// Long format for pandas: one row per controller and track.
std::string ComparisonCsv(const std::vector<EvalResult>& results);

// Writes all of the above into `dir` (created if needed), atomically per file.
void WriteEvalResults(const EvalResult& r, const std::string& dir);

}  // namespace pf
