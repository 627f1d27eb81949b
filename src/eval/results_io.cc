#include "eval/results_io.h"

#include <algorithm>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "common/io.h"

namespace pf {

namespace {

// Rounded to 6 decimals: enough for metres and m/s, stable across runs.
double R6(double v) { return std::stod(FormatFixed(v, 6)); }

nlohmann::ordered_json MetricsJson(const TrackMetrics& m, bool with_seed) {
  nlohmann::ordered_json j;
  if (with_seed) j["seed"] = m.seed;
  j["avg_cte"] = R6(m.avg_cte);
  j["max_cte"] = R6(m.max_cte);
  j["avg_abs_dv"] = R6(m.avg_abs_dv);
  j["max_abs_dv"] = R6(m.max_abs_dv);
  j["completion_pct"] = R6(m.completion_pct);
  j["steps"] = m.steps;
  if (with_seed) j["end_reason"] = EndReasonName(m.end_reason);
  return j;
}

std::string TrackName(std::size_t i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "track_%02zu", i + 1);
  return buf;
}

}  // namespace

std::string ResultsJson(const EvalResult& r) {
  nlohmann::ordered_json j;
  j["controller"] = r.controller;
  if (!r.provenance.empty()) j["provenance"] = nlohmann::ordered_json::parse(ProvenanceJson(r.provenance));
  j["tracks"] = nlohmann::ordered_json::array();
  for (const TrackResult& t : r.tracks) j["tracks"].push_back(MetricsJson(t.metrics, true));
  j["average"] = MetricsJson(r.average, false);
  return j.dump(2) + "\n";
}

std::string ResultsMarkdown(const EvalResult& r) {
  std::string out = "Performance of `" + r.controller + "` over " + std::to_string(r.tracks.size()) +
                    " test tracks\n\n"
                    "| Track | Seed | Avg cte [m] | Max cte [m] | Avg \\|Δv\\| [m/s] | Max \\|Δv\\| [m/s] | % of path | End |\n"
                    "|---:|---:|---:|---:|---:|---:|---:|:---|\n";
  for (std::size_t i = 0; i < r.tracks.size(); ++i) {
    const TrackMetrics& m = r.tracks[i].metrics;
    out += "| " + std::to_string(i + 1) + " | " + std::to_string(m.seed) + " | " + FormatFixed(m.avg_cte, 3) +
           " | " + FormatFixed(m.max_cte, 3) + " | " + FormatFixed(m.avg_abs_dv, 3) + " | " +
           FormatFixed(m.max_abs_dv, 3) + " | " + FormatFixed(m.completion_pct, 1) + " | " +
           EndReasonName(m.end_reason) + " |\n";
  }
  const TrackMetrics& a = r.average;
  out += "| **Avg** | | **" + FormatFixed(a.avg_cte, 3) + "** | **" + FormatFixed(a.max_cte, 3) + "** | **" +
         FormatFixed(a.avg_abs_dv, 3) + "** | **" + FormatFixed(a.max_abs_dv, 3) + "** | **" +
         FormatFixed(a.completion_pct, 1) + "** | |\n";
  return out;
}

std::string ResultsCsv(const EvalResult& r) {
  std::string out = "track,seed,avg_cte,max_cte,avg_abs_dv,max_abs_dv,completion_pct,steps,end_reason\n";
  auto row = [](const std::string& name, const std::string& seed, const TrackMetrics& m, const std::string& end) {
    return name + "," + seed + "," + FormatFixed(m.avg_cte, 6) + "," + FormatFixed(m.max_cte, 6) + "," +
           FormatFixed(m.avg_abs_dv, 6) + "," + FormatFixed(m.max_abs_dv, 6) + "," +
           FormatFixed(m.completion_pct, 6) + "," + std::to_string(m.steps) + "," + end + "\n";
  };
  for (std::size_t i = 0; i < r.tracks.size(); ++i) {
    const TrackMetrics& m = r.tracks[i].metrics;
    out += row(std::to_string(i + 1), std::to_string(m.seed), m, EndReasonName(m.end_reason));
  }
  // No average row: every row is one track, so pandas reads `track` and
  // `seed` as integers; the average is in results.json and results.md.
  return out;
}

std::string TrackLogCsv(const TrackResult& t) {
  std::string out =
      "t,x,y,theta,v,delta,a0,a1,cte,v_ref,s,reward,signed_cte,est_x,est_y,est_theta,est_v,applied_a0,applied_a1\n";
  out.reserve(out.size() + t.log.size() * 200);
  for (const StepRecord& s : t.log) {
    const double vals[] = {s.t,     s.x,     s.y,     s.theta,   s.v,     s.delta,      s.a0,
                           s.a1,    s.cte,   s.v_ref, s.s,       s.reward, s.signed_cte, s.est_x,
                           s.est_y, s.est_theta, s.est_v, s.applied_a0, s.applied_a1};
    for (std::size_t k = 0; k < std::size(vals); ++k) {
      if (k) out += ',';
      out += FormatFixed(vals[k], k == 0 ? 2 : 6);
    }
    out += '\n';
  }
  return out;
}

std::string TimingJson(const EvalResult& r) {
  nlohmann::ordered_json j;
  j["controller"] = r.controller;
  j["act_ms_mean"] = r.act_seconds_mean * 1e3;
  j["act_ms_median"] = r.act_seconds_median * 1e3;
  j["act_ms_max"] = r.act_seconds_max * 1e3;
  return j.dump(2) + "\n";
}

std::string ComparisonMarkdown(const std::vector<EvalResult>& results) {
  std::string out =
      "| Controller | Completed | Avg cte [m] | Max cte [m] | Worst max cte [m] | Avg \\|Δv\\| [m/s] | "
      "Max \\|Δv\\| [m/s] | % of path | Act median [ms] | Act max [ms] |\n"
      "|:---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const EvalResult& r : results) {
    const TrackMetrics& a = r.average;
    out += "| " + r.controller + " | " + std::to_string(CompletedTracks(r)) + "/" + std::to_string(r.tracks.size()) +
           " | " + FormatFixed(a.avg_cte, 3) + " | " + FormatFixed(a.max_cte, 3) + " | " +
           FormatFixed(WorstMaxCte(r), 3) + " | " + FormatFixed(a.avg_abs_dv, 3) + " | " +
           FormatFixed(a.max_abs_dv, 3) + " | " + FormatFixed(a.completion_pct, 1) + " | " +
           FormatFixed(r.act_seconds_median * 1e3, 4) + " | " + FormatFixed(r.act_seconds_max * 1e3, 3) + " |\n";
  }
  return out;
}

std::string ComparisonJson(const std::vector<EvalResult>& results) {
  nlohmann::ordered_json j = nlohmann::ordered_json::array();
  for (const EvalResult& r : results) {
    nlohmann::ordered_json e;
    e["controller"] = r.controller;
    e["tracks"] = r.tracks.size();
    e["completed"] = CompletedTracks(r);
    e["average"] = MetricsJson(r.average, false);
    e["worst_max_cte"] = R6(WorstMaxCte(r));
    e["act_ms_median"] = r.act_seconds_median * 1e3;
    e["act_ms_max"] = r.act_seconds_max * 1e3;
    if (!r.provenance.empty()) e["provenance"] = nlohmann::ordered_json::parse(ProvenanceJson(r.provenance));
    j.push_back(e);
  }
  return j.dump(2) + "\n";
}

std::string ComparisonCsv(const std::vector<EvalResult>& results) {
  std::string out =
      "controller,track,seed,avg_cte,max_cte,avg_abs_dv,max_abs_dv,completion_pct,steps,end_reason\n";
  for (const EvalResult& r : results)
    for (std::size_t i = 0; i < r.tracks.size(); ++i) {
      const TrackMetrics& m = r.tracks[i].metrics;
      out += r.controller + "," + std::to_string(i + 1) + "," + std::to_string(m.seed) + "," +
             FormatFixed(m.avg_cte, 6) + "," + FormatFixed(m.max_cte, 6) + "," + FormatFixed(m.avg_abs_dv, 6) +
             "," + FormatFixed(m.max_abs_dv, 6) + "," + FormatFixed(m.completion_pct, 6) + "," +
             std::to_string(m.steps) + "," + EndReasonName(m.end_reason) + "\n";
    }
  return out;
}

void WriteEvalResults(const EvalResult& r, const std::string& dir) {
  MakeDirs(dir);
  WriteFileAtomic(dir + "/results.json", ResultsJson(r));
  WriteFileAtomic(dir + "/results.md", ResultsMarkdown(r));
  WriteFileAtomic(dir + "/results.csv", ResultsCsv(r));
  WriteFileAtomic(dir + "/timing.json", TimingJson(r));
  for (std::size_t i = 0; i < r.tracks.size(); ++i) {
    const std::string base = dir + "/" + TrackName(i);
    WriteFileAtomic(base + ".csv", TrackLogCsv(r.tracks[i]));
    WriteFileAtomic(base + "_path.csv", PathToCsv(r.tracks[i].path));
  }
}

}  // namespace pf
