#include "eval/results_io.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "common/arithmetic.h"
#include "common/csv.h"
#include "common/error.h"
#include "common/io.h"
#include "common/one_line.h"
#include "common/json_strict.h"

namespace pf {

namespace {

// Rounded to 6 decimals: enough for metres and m/s, stable across runs.
double R6(double v) { return std::stod(FormatFixed(v, 6)); }

// `name`: a user path's (written in place of the seed); empty: by its seed.
nlohmann::ordered_json MetricsJson(const TrackMetrics& m, bool with_seed, const std::string& name = "") {
  nlohmann::ordered_json j;
  if (with_seed && !name.empty())
    j["path"] = name;
  else if (with_seed)
    j["seed"] = m.seed;
  j["avg_cte"] = R6(m.avg_cte);
  j["max_cte"] = R6(m.max_cte);
  j["avg_abs_dv"] = R6(m.avg_abs_dv);
  j["max_abs_dv"] = R6(m.max_abs_dv);
  j["completion_pct"] = R6(m.completion_pct);
  j["steps"] = m.steps;
  if (with_seed) j["end_reason"] = EndReasonName(m.end_reason);
  return j;
}

// Whether any track of any result was driven under a supervisor: only then
// do the files get the supervision columns (without one they are unchanged).
bool AnySupervised(const std::vector<EvalResult>& results) {
  return pf::AnySupervised(results, [](const EvalResult& r) -> const EvalResult& { return r; });
}

std::string TriggerNames(unsigned triggers) {
  std::string out;
  for (int k = 0; k < kNumShieldTriggers; ++k)
    if ((triggers >> k) & 1u) out += (out.empty() ? "" : "|") + std::string(kShieldTriggerNames[k]);
  return out;
}

nlohmann::ordered_json SupervisionJson(const SupervisionSummary& s) {
  nlohmann::ordered_json j;
  j["primary"] = s.primary;
  j["fallback"] = s.fallback;
  j["intervention_rate"] = R6(s.intervention_rate());
  j["fallback_steps"] = s.fallback_steps;
  j["steps"] = s.steps;
  j["handovers"] = s.handovers;
  nlohmann::ordered_json causes;
  for (int k = 0; k < kNumShieldTriggers; ++k) causes[kShieldTriggerNames[k]] = s.handover_causes[k];
  j["handover_causes"] = causes;
  return j;
}

// Whether the tracks are named paths (a folder of paths) rather than test
// tracks: the files then name each track by its path instead of its seed.
bool NamedTracks(const EvalResult& r) {
  return std::any_of(r.tracks.begin(), r.tracks.end(), [](const TrackResult& t) { return !t.name.empty(); });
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
  j["arithmetic"] = nlohmann::ordered_json::parse(ArithmeticJson(ThisBuildArithmetic()));
  j["tracks"] = nlohmann::ordered_json::array();
  for (const TrackResult& t : r.tracks) {
    nlohmann::ordered_json m = MetricsJson(t.metrics, true, t.name);
    if (t.supervision.active) {
      m["intervention_rate"] = R6(t.supervision.intervention_rate());
      m["handovers"] = t.supervision.handovers;
    }
    j["tracks"].push_back(m);
  }
  j["average"] = MetricsJson(r.average, false);
  if (const SupervisionSummary total = TotalSupervision(r); total.active) j["shield"] = SupervisionJson(total);
  return DumpJson(j, 2) + "\n";
}

std::string ResultsMarkdown(const EvalResult& r) {
  const SupervisionSummary total = TotalSupervision(r);
  const bool named = NamedTracks(r);
  std::string out = "Performance of `" + r.controller + "` over " + std::to_string(r.tracks.size()) +
                    (named ? (r.tracks.size() == 1 ? " path" : " paths")
                           : (r.tracks.size() == 1 ? " test track" : " test tracks")) + "\n\n| Track | " + (named ? "Path" : "Seed") +
                    " | Avg cte [m] | Max cte [m] | Avg \\|Δv\\| [m/s] | Max \\|Δv\\| [m/s] | % of path | End |";
  // Seeds right-aligned, path names left-aligned.
  const std::string rule =
      named ? "|---:|:---|---:|---:|---:|---:|---:|:---|" : "|---:|---:|---:|---:|---:|---:|---:|:---|";
  out += total.active ? " Fallback [% of steps] | Hand-overs |\n" + rule + "---:|---:|\n" : "\n" + rule + "\n";
  for (std::size_t i = 0; i < r.tracks.size(); ++i) {
    const TrackMetrics& m = r.tracks[i].metrics;
    std::string label = named ? r.tracks[i].name : std::to_string(m.seed);
    for (std::size_t at = 0; (at = label.find('|', at)) != std::string::npos; at += 2) label.replace(at, 1, "\\|");
    out += "| " + std::to_string(i + 1) + " | " + label + " | " + FormatFixed(m.avg_cte, 3) +
           " | " + FormatFixed(m.max_cte, 3) + " | " + FormatFixed(m.avg_abs_dv, 3) + " | " +
           FormatFixed(m.max_abs_dv, 3) + " | " + FormatFixed(m.completion_pct, 1) + " | " +
           EndReasonName(m.end_reason) + " |";
    const SupervisionSummary& sv = r.tracks[i].supervision;
    if (total.active)
      out += " " + FormatFixed(100.0 * sv.intervention_rate(), 1) + " | " + std::to_string(sv.handovers) + " |";
    out += "\n";
  }
  const TrackMetrics& a = r.average;
  out += "| **Avg** | | **" + FormatFixed(a.avg_cte, 3) + "** | **" + FormatFixed(a.max_cte, 3) + "** | **" +
         FormatFixed(a.avg_abs_dv, 3) + "** | **" + FormatFixed(a.max_abs_dv, 3) + "** | **" +
         FormatFixed(a.completion_pct, 1) + "** | |";
  if (total.active)
    out += " **" + FormatFixed(100.0 * total.intervention_rate(), 1) + "** | **" + std::to_string(total.handovers) +
           "** |";
  out += "\n";
  if (total.active)
    out += "\nShield: `" + total.primary + "` drove, the fallback `" + total.fallback + "` took over " +
           std::to_string(total.handovers) + " times and drove " + FormatFixed(100.0 * total.intervention_rate(), 1) +
           " % of the " + std::to_string(total.steps) + " steps (docs/safety.md).\n";
  return out;
}

std::string ResultsCsv(const EvalResult& r) {
  const bool supervised = AnySupervised({r});
  const bool named = NamedTracks(r);
  std::string out = std::string(named ? "track,path" : "track,seed") +
                    ",avg_cte,max_cte,avg_abs_dv,max_abs_dv,completion_pct,steps,end_reason";
  out += supervised ? ",intervention_rate,handovers\n" : "\n";
  auto row = [](const std::string& name, const std::string& seed, const TrackMetrics& m, const std::string& end) {
    return name + "," + seed + "," + FormatFixed(m.avg_cte, 6) + "," + FormatFixed(m.max_cte, 6) + "," +
           FormatFixed(m.avg_abs_dv, 6) + "," + FormatFixed(m.max_abs_dv, 6) + "," +
           FormatFixed(m.completion_pct, 6) + "," + std::to_string(m.steps) + "," + end;
  };
  for (std::size_t i = 0; i < r.tracks.size(); ++i) {
    const TrackMetrics& m = r.tracks[i].metrics;
    out += row(std::to_string(i + 1), named ? CsvField(r.tracks[i].name) : std::to_string(m.seed), m,
               EndReasonName(m.end_reason));
    const SupervisionSummary& sv = r.tracks[i].supervision;
    if (supervised) out += "," + FormatFixed(sv.intervention_rate(), 6) + "," + std::to_string(sv.handovers);
    out += "\n";
  }
  // No average row: every row is one track, so pandas reads `track` and
  // `seed` as integers (`path`, for a folder of paths, as its names); the average is in results.json and results.md.
  return out;
}

std::string TrackLogCsv(const TrackResult& t) {
  // Under a supervisor two more columns: who acted (the primary's or the
  // fallback's name) and the triggers the primary's proposal raised.
  const bool supervised = t.supervision.active;
  std::string out =
      "t,x,y,theta,v,delta,a0,a1,cte,v_ref,s,reward,signed_cte,est_x,est_y,est_theta,est_v,applied_a0,applied_a1";
  out += supervised ? ",actor,triggers\n" : "\n";
  out.reserve(out.size() + t.log.size() * 200);
  for (const StepRecord& s : t.log) {
    const double vals[] = {s.t,     s.x,     s.y,     s.theta,   s.v,     s.delta,      s.a0,
                           s.a1,    s.cte,   s.v_ref, s.s,       s.reward, s.signed_cte, s.est_x,
                           s.est_y, s.est_theta, s.est_v, s.applied_a0, s.applied_a1};
    for (std::size_t k = 0; k < std::size(vals); ++k) {
      if (k) out += ',';
      out += FormatFixed(vals[k], k == 0 ? 2 : 6);
    }
    if (supervised)
      out += "," + (s.actor == 1 ? t.supervision.fallback : t.supervision.primary) + "," + TriggerNames(s.triggers);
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
  return DumpJson(j, 2) + "\n";
}

ComparisonRow ComparisonRowOf(const EvalResult& r) {
  ComparisonRow row;
  row.controller = r.controller;
  row.tracks = static_cast<int>(r.tracks.size());
  row.completed = CompletedTracks(r);
  row.average = r.average;
  row.worst_max_cte = WorstMaxCte(r);
  row.act_ms_median = r.act_seconds_median * 1e3;
  row.act_ms_max = r.act_seconds_max * 1e3;
  if (const SupervisionSummary sv = TotalSupervision(r); sv.active) {
    row.supervised = true;
    row.fallback_pct = 100.0 * sv.intervention_rate();
    row.handovers = sv.handovers;
  }
  return row;
}

std::vector<ComparisonRow> ParseComparisonRows(const std::string& json, const std::string& where) {
  nlohmann::json entries;
  try {
    entries = nlohmann::json::parse(json);
  } catch (const nlohmann::json::exception& e) {
    throw Error(where + ": not JSON (" + OneLine(e.what()) + ")");
  }
  if (!entries.is_array()) throw Error(where + ": expected an array of controllers");
  std::vector<ComparisonRow> rows;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const nlohmann::json& e = entries[i];
    const std::string at = where + ": entry " + std::to_string(i + 1);
    auto number = [&](const nlohmann::json& o, const char* key) {
      if (!o.is_object() || !o.contains(key) || !o.at(key).is_number())
        throw Error(at + ": '" + key + "' missing or not a number");
      return o.at(key).get<double>();
    };
    if (!e.is_object() || !e.contains("controller") || !e.at("controller").is_string())
      throw Error(at + ": no 'controller' name");
    ComparisonRow row;
    row.controller = e.at("controller").get<std::string>();
    row.tracks = static_cast<int>(number(e, "tracks"));
    row.completed = static_cast<int>(number(e, "completed"));
    if (!e.contains("average")) throw Error(at + ": no 'average'");
    const nlohmann::json& a = e.at("average");
    row.average.avg_cte = number(a, "avg_cte");
    row.average.max_cte = number(a, "max_cte");
    row.average.avg_abs_dv = number(a, "avg_abs_dv");
    row.average.max_abs_dv = number(a, "max_abs_dv");
    row.average.completion_pct = number(a, "completion_pct");
    row.worst_max_cte = number(e, "worst_max_cte");
    row.act_ms_median = number(e, "act_ms_median");
    row.act_ms_max = number(e, "act_ms_max");
    if (e.contains("shield")) {
      row.supervised = true;
      row.fallback_pct = 100.0 * number(e.at("shield"), "intervention_rate");
      row.handovers = static_cast<int>(number(e.at("shield"), "handovers"));
    }
    rows.push_back(row);
  }
  return rows;
}

TextTable ComparisonTable(const std::vector<ComparisonRow>& rows) {
  const bool supervised = std::any_of(rows.begin(), rows.end(), [](const ComparisonRow& r) { return r.supervised; });
  TextTable t;
  t.header = {"Controller",        "Completed",         "Avg cte [m]",     "Max cte [m]",    "Worst max cte [m]",
              "Avg |Δv| [m/s]",    "Max |Δv| [m/s]",    "% of path",       "Act median [ms]", "Act max [ms]"};
  if (supervised) t.header.insert(t.header.end(), {"Fallback [% of steps]", "Hand-overs"});
  for (const ComparisonRow& r : rows) {
    const TrackMetrics& a = r.average;
    std::vector<std::string> cells = {r.controller,
                                      std::to_string(r.completed) + "/" + std::to_string(r.tracks),
                                      FormatFixed(a.avg_cte, 3),
                                      FormatFixed(a.max_cte, 3),
                                      FormatFixed(r.worst_max_cte, 3),
                                      FormatFixed(a.avg_abs_dv, 3),
                                      FormatFixed(a.max_abs_dv, 3),
                                      FormatFixed(a.completion_pct, 1),
                                      FormatFixed(r.act_ms_median, 4),
                                      FormatFixed(r.act_ms_max, 3)};
    if (supervised) {
      cells.push_back(r.supervised ? FormatFixed(r.fallback_pct, 1) : "–");
      cells.push_back(r.supervised ? std::to_string(r.handovers) : "–");
    }
    t.rows.push_back(std::move(cells));
  }
  return t;
}

std::string MarkdownTable(const TextTable& t) {
  auto line = [](const std::vector<std::string>& cells) {
    std::string out = "|";
    for (const std::string& c : cells) {
      out += " ";
      for (char ch : c) out += ch == '|' ? std::string("\\|") : std::string(1, ch);
      out += " |";
    }
    return out + "\n";
  };
  std::string out = line(t.header) + "|";
  for (std::size_t i = 0; i < t.header.size(); ++i) out += i == 0 ? ":---|" : "---:|";
  out += "\n";
  for (const auto& row : t.rows) out += line(row);
  return out;
}

std::string ComparisonMarkdown(const std::vector<EvalResult>& results) {
  std::vector<ComparisonRow> rows;
  for (const EvalResult& r : results) rows.push_back(ComparisonRowOf(r));
  return MarkdownTable(ComparisonTable(rows));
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
    e["arithmetic"] = nlohmann::ordered_json::parse(ArithmeticJson(ThisBuildArithmetic()));
    if (const SupervisionSummary sv = TotalSupervision(r); sv.active) e["shield"] = SupervisionJson(sv);
    j.push_back(e);
  }
  return DumpJson(j, 2) + "\n";
}

std::string ComparisonCsv(const std::vector<EvalResult>& results) {
  const bool supervised = AnySupervised(results);
  const bool named = std::any_of(results.begin(), results.end(), NamedTracks);
  std::string out = std::string(named ? "controller,track,path" : "controller,track,seed") +
                    ",avg_cte,max_cte,avg_abs_dv,max_abs_dv,completion_pct,steps,end_reason";
  out += supervised ? ",intervention_rate,handovers\n" : "\n";
  for (const EvalResult& r : results)
    for (std::size_t i = 0; i < r.tracks.size(); ++i) {
      const TrackMetrics& m = r.tracks[i].metrics;
      out += r.controller + "," + std::to_string(i + 1) + "," +
             (named ? CsvField(r.tracks[i].name) : std::to_string(m.seed)) + "," +
             FormatFixed(m.avg_cte, 6) + "," + FormatFixed(m.max_cte, 6) + "," + FormatFixed(m.avg_abs_dv, 6) +
             "," + FormatFixed(m.max_abs_dv, 6) + "," + FormatFixed(m.completion_pct, 6) + "," +
             std::to_string(m.steps) + "," + EndReasonName(m.end_reason);
      // Rows of unsupervised controllers leave the two columns empty.
      const SupervisionSummary& sv = r.tracks[i].supervision;
      if (supervised)
        out += sv.active ? "," + FormatFixed(sv.intervention_rate(), 6) + "," + std::to_string(sv.handovers) : ",,";
      out += "\n";
    }
  return out;
}

void WriteEvalResults(const EvalResult& r, const std::string& dir) {
  MakeDirs(dir);
  for (std::size_t i = 0; i < r.tracks.size(); ++i) {
    const std::string base = dir + "/" + TrackName(i);
    WriteFileAtomic(base + ".csv", TrackLogCsv(r.tracks[i]));
    WriteFileAtomic(base + "_path.csv", PathToCsv(r.tracks[i].path));
  }
  WriteFileAtomic(dir + "/results.md", ResultsMarkdown(r));
  WriteFileAtomic(dir + "/results.csv", ResultsCsv(r));
  WriteFileAtomic(dir + "/timing.json", TimingJson(r));
  WriteFileAtomic(dir + "/results.json", ResultsJson(r));  // last: the folder is complete
}

namespace {

bool IsTrackLog(const std::string& name) {
  return name.size() > 10 && name.rfind("track_", 0) == 0 && name.compare(name.size() - 4, 4, ".csv") == 0;
}

}  // namespace

void ClearEvalResults(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  RemoveRegularFile(dir + "/results.json");
  for (const char* f : {"results.md", "results.csv", "timing.json"}) RemoveRegularFile(dir + "/" + f);
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec))
    if (IsTrackLog(e.path().filename().string())) RemoveRegularFile(e.path().string());
}

void ClearComparison(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  RemoveRegularFile(dir + "/comparison.json");
  for (const char* f : {"comparison.md", "comparison.csv"}) RemoveRegularFile(dir + "/" + f);
  std::vector<std::string> evals;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec))
    if (e.is_directory(ec) && !e.is_symlink(ec) &&
        (FileExists(e.path().string() + "/results.json") || FileExists(e.path().string() + "/results.md") ||
         FileExists(e.path().string() + "/track_01.csv")))
      evals.push_back(e.path().string());
  for (const std::string& e : evals) {
    ClearEvalResults(e);
    fs::remove(e, ec);  // only if nothing else is left in it
  }
}

}  // namespace pf
